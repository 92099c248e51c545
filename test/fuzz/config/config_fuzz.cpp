// Fuzzes both configuration loaders with one input. Besides "never crash", it checks that a
// configuration that loads reads back identically from its own rendering, and that every
// problem is one line naming something.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/config/config.hpp"
#include "core/config/schedule.hpp"

namespace {

void require(bool condition) {
  if (!condition) __builtin_trap();
}

void checkProblems(const std::vector<gatsbi::config::Problem>& problems) {
  require(problems.size() <= gatsbi::config::kMaxProblems + 1);
  for (const auto& p : problems) {
    const std::string line = gatsbi::config::formatProblem("fuzz.toml", p);
    require(line.find('\n') == std::string::npos && line.find('\r') == std::string::npos);
    require(!p.message.empty());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  const gatsbi::config::LoadResult config = gatsbi::config::loadConfig(text, "fuzz.toml");
  checkProblems(config.problems);
  if (config.ok()) {
    const std::string rendered = gatsbi::config::renderConfigToml(config.params);
    const gatsbi::config::LoadResult again = gatsbi::config::loadConfig(rendered, "rendered.toml");
    require(again.ok());
    require(again.params == config.params);
  }

  const gatsbi::config::ScheduleResult schedule = gatsbi::config::loadSchedule(text, "fuzz.toml");
  checkProblems(schedule.problems);
  if (schedule.ok()) {
    require(!schedule.tasks.empty() && schedule.tasks.size() <= gatsbi::config::kMaxTasks);
    checkProblems(gatsbi::config::checkScheduleAgainstParams(config.params, schedule.tasks));
  }
  return 0;
}
