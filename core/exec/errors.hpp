#pragma once
// Internal-error registry: a code, how often it happened, and the last place and time it was
// recorded. Fixed storage (one slot per code); recording never allocates. The telemetry task
// copies it into the flight log. Asserts are for programmer errors; everything a fault in
// flight can cause is recorded here instead.
#include <array>
#include <cstdint>
#include <string_view>

#include "core/exec/clock.hpp"

namespace gatsbi::exec {

enum class ErrorCode : std::uint16_t {
  kNone = 0,
  kArenaExhausted,
  kTaskOverrun,
  kTaskSlip,
  kLogBufferFull,
  kLogStorage,
  kConfigInvalid,
  kLidarMalformed,
  kMavlinkMalformed,
  kLinkLost,
  kMapOverCap,
  kPlannerFailed,
  kDetectorUnavailable,
  kInternal,  // anything else that is our own fault; the place says where
  kCount
};
std::string_view toString(ErrorCode code);

struct ErrorEntry {
  std::uint64_t count = 0;
  std::string_view last_place;  // a string literal: "file.cpp:123"
  TimeUs last_time_us = 0;
};

class ErrorRegistry {
 public:
  void record(ErrorCode code, std::string_view place, TimeUs now_us = 0) {
    auto& e = entries_[index(code)];
    ++e.count;
    e.last_place = place;
    e.last_time_us = now_us;
  }
  const ErrorEntry& entry(ErrorCode code) const { return entries_[index(code)]; }
  std::uint64_t total() const {
    std::uint64_t n = 0;
    for (const auto& e : entries_) n += e.count;
    return n;
  }
  void clear() { entries_.fill(ErrorEntry{}); }

 private:
  static std::size_t index(ErrorCode c) {
    const auto i = static_cast<std::size_t>(c);
    return i < kSlots ? i : static_cast<std::size_t>(ErrorCode::kInternal);
  }
  static constexpr std::size_t kSlots = static_cast<std::size_t>(ErrorCode::kCount);
  std::array<ErrorEntry, kSlots> entries_{};
};

// The process's registry. Single-threaded executive: no lock.
ErrorRegistry& errors();

#define GATSBI_STRINGIFY_INNER(x) #x
#define GATSBI_STRINGIFY(x) GATSBI_STRINGIFY_INNER(x)
#define GATSBI_HERE __FILE__ ":" GATSBI_STRINGIFY(__LINE__)

}  // namespace gatsbi::exec
