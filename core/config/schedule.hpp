#pragma once
// Loading the task schedule (config/schedule.toml): one [[task]] row per scheduler task with its
// rate, budget, kind and order. This module checks each row on its own (types, ranges, unknown
// keys, duplicate names and orders); whether the rates divide the base rate and the budgets fit
// a frame is the scheduler's check, made against exec.base_rate_hz and exec.frame_margin_pct.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/config/params.hpp"
#include "core/config/problem.hpp"
#include "core/config/schema.hpp"

namespace gatsbi::config {

enum class TaskKind : std::uint8_t { kFixed, kAnytime };
inline constexpr std::array<std::string_view, 2> kTaskKindNames{"fixed", "anytime"};
std::string_view toString(TaskKind v);

template <>
struct EnumNames<TaskKind> {
  static constexpr std::span<const std::string_view> kNames{kTaskKindNames};
};

inline constexpr std::size_t kMaxTasks = 32;

struct TaskEntry {
  std::string name;            // [a-z][a-z0-9_]*, unique
  std::uint32_t rate_hz = 0;   // how often the task is due
  std::uint32_t budget_us = 0; // time it may use each time it runs (anytime: its slice per run)
  TaskKind kind = TaskKind::kFixed;
  std::uint32_t order = 0;     // run order within a frame, ascending, unique
  bool operator==(const TaskEntry&) const = default;
};

struct ScheduleResult {
  std::vector<TaskEntry> tasks;   // in file order
  std::vector<Problem> problems;  // empty when the schedule is valid
  bool ok() const { return problems.empty(); }
};

// Parses and checks a schedule text. Every row must give every field.
ScheduleResult loadSchedule(std::string_view toml_text, std::string_view source_name);

// The fields of a task row (for the docs and the tests).
std::span<const Spec<TaskEntry>> taskSchema();

// Rules that tie the two files together: the log_flush row runs at log.flush_rate_hz and the
// setpoint_stream row at mavlink.setpoint_rate_hz, when those rows exist. Problems name the task
// row ("task[4].rate_hz").
std::vector<Problem> checkScheduleAgainstParams(const Params& params,
                                                std::span<const TaskEntry> tasks);

}  // namespace gatsbi::config
