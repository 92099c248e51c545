#include "core/config/schedule.hpp"

#include <array>
#include <optional>

#include "core/config/text.hpp"
#include "core/config/toml_check.hpp"

namespace gatsbi::config {

namespace {

using detail::ProblemSink;

#define GATSBI_TASK_FIELD(member) bindMember<&TaskEntry::member, TaskEntry>(#member)

// Every field of a row is required, so the defaults here are only placeholders.
constexpr std::array kTaskSchema{
    textParam(GATSBI_TASK_FIELD(name), TextFormat::kName, "task",
              "Unique name; the scheduler's counters and the log know the task by it."),
    intParam(GATSBI_TASK_FIELD(rate_hz), "Hz", 1, 1, 1000,
             "How often the task is due; the scheduler requires it to divide exec.base_rate_hz."),
    intParam(GATSBI_TASK_FIELD(budget_us), "us", 1, 1, 1000000,
             "Time the task may use each time it runs (anytime tasks: the slice it is offered)."),
    enumParam(GATSBI_TASK_FIELD(kind), "fixed",
              "fixed: runs in every frame it is due; anytime: runs in what is left, resumes later."),
    intParam(GATSBI_TASK_FIELD(order), "", 0, 0, 65535,
             "Position within a frame: lower runs first; unique."),
};

#undef GATSBI_TASK_FIELD

static_assert(firstInconsistentRow(kTaskSchema) == kTaskSchema.size(),
              "a task field row disagrees with its member or its default");

constexpr std::string_view kTaskKey = "task";

std::string fieldList() {
  std::string out;
  for (const auto& s : kTaskSchema) {
    if (!out.empty()) out += ", ";
    out += s.key;
  }
  return out;
}

std::string rowKey(std::size_t i) {
  return std::string(kTaskKey) + "[" + text::integer(static_cast<std::int64_t>(i)) + "]";
}

// Checks one row; returns whether it is complete and valid.
bool loadRow(std::size_t index, const toml::node& node, TaskEntry& entry, ProblemSink& sink) {
  const std::string row = rowKey(index);
  const toml::table* table = node.as_table();
  if (table == nullptr) {
    sink.add(row, detail::describeNode(node) + " is " + std::string(detail::nodeTypeName(node)) +
                      ", expected a table with " + fieldList(),
             node.source());
    return false;
  }
  bool good = true;
  std::array<bool, kTaskSchema.size()> given{};
  for (auto&& [key, value] : *table) {
    const std::string full = row + "." + std::string(key.str());
    std::size_t field = 0;
    while (field < kTaskSchema.size() && kTaskSchema[field].key != key.str()) ++field;
    if (field == kTaskSchema.size()) {
      sink.add(text::printableKey(full), "unknown key; a task row has " + fieldList(), key.source());
      good = false;
      continue;
    }
    given[field] = true;
    const auto& spec = kTaskSchema[field];
    if (std::optional<Value> v = detail::checkValue(value, spec.rule, full, sink)) {
      spec.bind.assign(entry, *v);
    } else {
      good = false;
    }
  }
  for (std::size_t field = 0; field < kTaskSchema.size(); ++field) {
    if (given[field]) continue;
    const auto& spec = kTaskSchema[field];
    sink.add(row + "." + std::string(spec.key), "is missing, expected " + text::expected(spec.rule),
             table->source());
    good = false;
  }
  return good;
}

void checkUnique(const std::vector<TaskEntry>& tasks, const std::vector<bool>& valid,
                 ProblemSink& sink) {
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (!valid[i]) continue;
    for (std::size_t j = 0; j < i; ++j) {
      if (!valid[j]) continue;
      if (tasks[i].name == tasks[j].name) {
        sink.add(rowKey(i) + ".name",
                 text::quoted(tasks[i].name) + " is already the name of " + rowKey(j));
      }
      if (tasks[i].order == tasks[j].order) {
        sink.add(rowKey(i) + ".order", text::integer(tasks[i].order) + " is already the order of " +
                                           rowKey(j) + " (" + tasks[j].name + ")");
      }
    }
  }
}

}  // namespace

std::string_view toString(TaskKind v) {
  const auto i = static_cast<std::size_t>(v);
  return i < kTaskKindNames.size() ? kTaskKindNames[i] : std::string_view("?");
}

std::span<const Spec<TaskEntry>> taskSchema() { return kTaskSchema; }

ScheduleResult loadSchedule(std::string_view toml_text, std::string_view source_name) {
  ScheduleResult result;
  ProblemSink sink(result.problems);
  const std::optional<toml::table> root = detail::parseText(toml_text, source_name, sink);
  if (root) {
    const toml::node* rows = nullptr;
    for (auto&& [key, node] : *root) {
      if (key.str() == kTaskKey) {
        rows = &node;
      } else {
        sink.add(text::printableKey(key.str()),
                 "unknown key; a schedule holds only [[task]] rows", key.source());
      }
    }
    const toml::array* list = rows != nullptr ? rows->as_array() : nullptr;
    const std::string range = "1 to " + text::integer(kMaxTasks) + " [[task]] rows";
    if (rows == nullptr) {
      sink.add(std::string(kTaskKey), "is missing, expected " + range);
    } else if (list == nullptr) {
      sink.add(std::string(kTaskKey), detail::describeNode(*rows) + " is " +
                                          std::string(detail::nodeTypeName(*rows)) + ", expected " + range,
               rows->source());
    } else if (list->empty() || list->size() > kMaxTasks) {
      sink.add(std::string(kTaskKey),
               "has " + text::integer(static_cast<std::int64_t>(list->size())) + " rows, expected " + range,
               rows->source());
    } else {
      result.tasks.resize(list->size());
      std::vector<bool> valid(list->size(), false);
      for (std::size_t i = 0; i < list->size(); ++i) {
        valid[i] = loadRow(i, (*list)[i], result.tasks[i], sink);
      }
      checkUnique(result.tasks, valid, sink);
    }
  }
  sink.finish();
  return result;
}

std::vector<Problem> checkScheduleAgainstParams(const Params& params,
                                                std::span<const TaskEntry> tasks) {
  struct Tie {
    std::string_view task;
    std::string_view key;
    std::uint32_t rate_hz;
  };
  const std::array<Tie, 2> ties{
      Tie{"log_flush", "log.flush_rate_hz", params.log.flush_rate_hz},
      Tie{"setpoint_stream", "mavlink.setpoint_rate_hz", params.mavlink.setpoint_rate_hz},
  };
  std::vector<Problem> problems;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    for (const Tie& t : ties) {
      if (tasks[i].name != t.task || tasks[i].rate_hz == t.rate_hz) continue;
      Problem p;
      p.key = rowKey(i) + ".rate_hz";
      p.message = text::integer(tasks[i].rate_hz) + " Hz differs from " + std::string(t.key) + " (" +
                  text::integer(t.rate_hz) + " Hz), which sets the " + std::string(t.task) + " rate";
      problems.push_back(std::move(p));
    }
  }
  return problems;
}

}  // namespace gatsbi::config
