// loadSchedule(): task rows, with problems that name the row and the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/config/schedule.hpp"

namespace gatsbi::config {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::SizeIs;

std::vector<std::string> problems(const std::string& text) {
  std::vector<std::string> out;
  for (const Problem& p : loadSchedule(text, "s.toml").problems) out.push_back(formatProblem("s.toml", p));
  return out;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string row(const std::string& name, int rate_hz, int budget_us, const std::string& kind, int order) {
  return "[[task]]\nname = \"" + name + "\"\nrate_hz = " + std::to_string(rate_hz) +
         "\nbudget_us = " + std::to_string(budget_us) + "\nkind = \"" + kind +
         "\"\norder = " + std::to_string(order) + "\n";
}

TEST(LoadSchedule, RowsInFileOrder) {
  const ScheduleResult r =
      loadSchedule(row("lidar_rx", 100, 1500, "fixed", 10) + row("planner", 100, 3000, "anytime", 5), "s");
  ASSERT_TRUE(r.ok()) << formatProblems("s", r.problems);
  EXPECT_THAT(r.tasks, ElementsAre(TaskEntry{"lidar_rx", 100, 1500, TaskKind::kFixed, 10},
                                   TaskEntry{"planner", 100, 3000, TaskKind::kAnytime, 5}));
}

TEST(LoadSchedule, ShippedScheduleIsValidAndFitsTheFrame) {
  const ScheduleResult s = loadSchedule(readFile(std::string(GATSBI_SOURCE_DIR) + "/config/schedule.toml"),
                                        "schedule.toml");
  ASSERT_TRUE(s.ok()) << formatProblems("schedule.toml", s.problems);
  // Which names the table holds is the firmware's check (every row a task of the build, every
  // task of the build a row: test/component/firmware).
  EXPECT_FALSE(s.tasks.empty());
  for (const char* config : {"config/companion.toml", "config/sitl.toml"}) {
    const LoadResult c = loadConfig(readFile(std::string(GATSBI_SOURCE_DIR) + "/" + config), config);
    ASSERT_TRUE(c.ok()) << formatProblems(config, c.problems);
    EXPECT_THAT(checkScheduleAgainstParams(c.params, s.tasks), IsEmpty()) << config;
    // The scheduler owns this check; here it guards the shipped numbers: every rate divides the
    // base rate, the worst frame (all fixed tasks due) fits the frame less its margin, and each
    // anytime task's cap (it gets what the fixed tasks leave) fits that usable frame.
    const std::uint64_t frame_us = 1000000u / c.params.exec.base_rate_hz;
    const std::uint64_t usable_us = frame_us * (100u - c.params.exec.frame_margin_pct) / 100u;
    std::uint64_t worst_us = 0;
    for (const TaskEntry& t : s.tasks) {
      EXPECT_EQ(c.params.exec.base_rate_hz % t.rate_hz, 0u) << t.name;
      if (t.kind == TaskKind::kFixed) worst_us += t.budget_us;
      else EXPECT_LE(t.budget_us, usable_us) << t.name;
    }
    EXPECT_LE(worst_us, usable_us) << config;
  }
  for (const TaskEntry& t : s.tasks) {
    const bool anytime = t.name == "mission" || t.name == "planner" || t.name == "detector";
    EXPECT_EQ(t.kind, anytime ? TaskKind::kAnytime : TaskKind::kFixed) << t.name;
  }
}

TEST(LoadSchedule, FieldsAreCheckedLikeParameters) {
  EXPECT_THAT(problems(row("log_flush", 0, 500, "fixed", 10)),
              ElementsAre("s.toml: task[0].rate_hz: 0 is out of range [1, 1000] Hz"));
  EXPECT_THAT(problems(row("a", 10, 1, "fixed", 1) + row("log_flush", 1001, 500, "fixed", 10)),
              ElementsAre("s.toml: task[1].rate_hz: 1001 is out of range [1, 1000] Hz"));
  EXPECT_THAT(problems(row("log_flush", 10, 0, "fixed", 10)),
              ElementsAre("s.toml: task[0].budget_us: 0 is out of range [1, 1000000] us"));
  EXPECT_THAT(problems(row("log_flush", 10, 500, "periodic", 10)),
              ElementsAre("s.toml: task[0].kind: \"periodic\" is not one of fixed, anytime"));
  EXPECT_THAT(problems(row("log_flush", 10, 500, "fixed", -1)),
              ElementsAre("s.toml: task[0].order: -1 is out of range [0, 65535]"));
  EXPECT_THAT(problems("[[task]]\nname = \"a\"\nrate_hz = 10.5\nbudget_us = 1\nkind = \"fixed\"\norder = 1\n"),
              ElementsAre("s.toml: task[0].rate_hz: 10.5 is a float, expected an integer in [1, 1000] Hz"));
  for (const char* bad : {"", "Lidar", "a-b", "9lives", "a_very_long_task_name_of_32_chars"}) {
    const auto p = problems(row(bad, 10, 500, "fixed", 10));
    ASSERT_THAT(p, SizeIs(1)) << bad;
    EXPECT_THAT(p[0], HasSubstr("s.toml: task[0].name: \"" + std::string(bad) + "\" is not valid, expected a "
                                "lower-case name"));
  }
}

TEST(LoadSchedule, MissingAndUnknownFields) {
  EXPECT_THAT(problems("[[task]]\nname = \"log_flush\"\nrate_hz = 10\nbudgt_us = 5\nkind = \"fixed\"\n"),
              ElementsAre("s.toml: task[0].budget_us: is missing, expected an integer in [1, 1000000] us",
                          "s.toml: task[0].order: is missing, expected an integer in [0, 65535]",
                          "s.toml: task[0].budgt_us: unknown key; a task row has name, rate_hz, budget_us, "
                          "kind, order"));
}

TEST(LoadSchedule, DuplicateNamesAndOrders) {
  EXPECT_THAT(problems(row("telemetry", 1, 300, "fixed", 10) + row("lidar_rx", 100, 1500, "fixed", 20) +
                       row("telemetry", 1, 300, "fixed", 30)),
              ElementsAre("s.toml: task[2].name: \"telemetry\" is already the name of task[0]"));
  EXPECT_THAT(problems(row("telemetry", 1, 300, "fixed", 10) + row("lidar_rx", 100, 1500, "fixed", 10)),
              ElementsAre("s.toml: task[1].order: 10 is already the order of task[0] (telemetry)"));
}

TEST(LoadSchedule, ShapeOfTheFile) {
  EXPECT_THAT(problems(""), ElementsAre("s.toml: task: is missing, expected 1 to 32 [[task]] rows"));
  EXPECT_THAT(problems("task = []\n"), ElementsAre("s.toml: task: has 0 rows, expected 1 to 32 [[task]] rows"));
  EXPECT_THAT(problems("task = 3\n"),
              ElementsAre("s.toml: task: 3 is an integer, expected 1 to 32 [[task]] rows"));
  EXPECT_THAT(problems("[task]\nname = \"a\"\n"),
              ElementsAre("s.toml: task: {...} is a table, expected 1 to 32 [[task]] rows"));
  EXPECT_THAT(problems("task = [1]\n"),
              ElementsAre("s.toml: task[0]: 1 is an integer, expected a table with name, rate_hz, budget_us, "
                          "kind, order"));
  EXPECT_THAT(problems(row("a", 10, 1, "fixed", 1) + "[extra]\n"),
              ElementsAre(HasSubstr("s.toml: extra: unknown key; a schedule holds only [[task]] rows")));
  std::string many;
  for (int i = 0; i <= static_cast<int>(kMaxTasks); ++i) many += row("t" + std::to_string(i), 1, 1, "fixed", i);
  EXPECT_THAT(problems(many), ElementsAre("s.toml: task: has 33 rows, expected 1 to 32 [[task]] rows"));
}

TEST(LoadSchedule, SyntaxErrorGivesLineAndColumn) {
  const ScheduleResult r = loadSchedule("[[task]]\nname = \"a\"\nrate_hz = \n", "s.toml");
  ASSERT_THAT(r.problems, SizeIs(1));
  EXPECT_THAT(formatProblem("s.toml", r.problems[0]), ::testing::StartsWith("s.toml:3:"));
  EXPECT_THAT(formatProblem("s.toml", r.problems[0]), HasSubstr("syntax error"));
}

TEST(CheckScheduleAgainstParams, RatesSetInTheConfigMustMatchTheirRows) {
  Params p;
  p.log.flush_rate_hz = 20;
  const std::vector<TaskEntry> tasks{{"lidar_rx", 100, 1500, TaskKind::kFixed, 10},
                                     {"log_flush", 10, 500, TaskKind::kFixed, 20},
                                     {"setpoint_stream", 20, 200, TaskKind::kFixed, 30}};
  const auto problems = checkScheduleAgainstParams(p, tasks);
  ASSERT_THAT(problems, SizeIs(1));
  EXPECT_EQ(formatProblem("schedule.toml", problems[0]),
            "schedule.toml: task[1].rate_hz: 10 Hz differs from log.flush_rate_hz (20 Hz), which sets the "
            "log_flush rate");
}

TEST(ToString, TaskKinds) {
  EXPECT_EQ(toString(TaskKind::kFixed), "fixed");
  EXPECT_EQ(toString(TaskKind::kAnytime), "anytime");
}

}  // namespace
}  // namespace gatsbi::config
