#pragma once
// Scheduler shells of the inspection (DESIGN.md §2: thin tasks around the algorithm libraries).
//  - planner (anytime): one slice of the GATSBI loop (core/mission/planner.hpp) per frame.
//  - map_integrate is gated by the planner: while candidate generation reads the map (a few frames
//    per iteration) the pending revolution waits; the newest one is integrated afterwards.
//  - the planner's counters go into the telemetry burst.
#include <cstdio>

#include "core/exec/clock.hpp"
#include "core/exec/scheduler.hpp"
#include "core/log/records.hpp"
#include "core/log/writer.hpp"
#include "core/mission/planner.hpp"
#include "firmware/flight_tasks.hpp"

namespace gatsbi::firmware {

class PlannerTask final : public exec::Task {
 public:
  explicit PlannerTask(mission::InspectionPlanner* planner = nullptr) : planner_(planner) {}
  void set(mission::InspectionPlanner* planner) { planner_ = planner; }
  void run(exec::Budget& budget) override {
    if (planner_ != nullptr) planner_->step(budget);
  }

 private:
  mission::InspectionPlanner* planner_;
};

class GatedTask final : public exec::Task {
 public:
  explicit GatedTask(exec::Task& inner, const mission::InspectionPlanner* planner = nullptr) : inner_(inner), planner_(planner) {}
  void set(const mission::InspectionPlanner* planner) { planner_ = planner; }
  void run(exec::Budget& budget) override {
    if (planner_ != nullptr && planner_->mapFrozen()) {
      ++deferred_;
      return;
    }
    inner_.run(budget);
  }
  std::uint64_t deferred() const { return deferred_; }

 private:
  exec::Task& inner_;
  const mission::InspectionPlanner* planner_;
  std::uint64_t deferred_ = 0;
};

class PlannerTelemetry final : public TelemetrySource {
 public:
  explicit PlannerTelemetry(const GatedTask& map_gate) : gate_(map_gate) {}
  void set(const mission::InspectionPlanner* planner) { planner_ = planner; }
  void writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) override {
    if (planner_ == nullptr) return;
    char text[640];
    std::size_t n = planner_->describe({text, 560});
    const int m = std::snprintf(text + n, sizeof text - n, " map_deferred=%llu", static_cast<unsigned long long>(gate_.deferred()));
    if (m > 0) n += static_cast<std::size_t>(m) < sizeof text - n ? static_cast<std::size_t>(m) : sizeof text - n - 1;
    log.write(now_us, log::KvRecord{"planner", std::string_view(text, n)});
  }

 private:
  const mission::InspectionPlanner* planner_ = nullptr;
  const GatedTask& gate_;
};

}  // namespace gatsbi::firmware
