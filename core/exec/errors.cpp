#include "core/exec/errors.hpp"

namespace gatsbi::exec {

std::string_view toString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kNone: return "none";
    case ErrorCode::kArenaExhausted: return "arena_exhausted";
    case ErrorCode::kTaskOverrun: return "task_overrun";
    case ErrorCode::kTaskSlip: return "task_slip";
    case ErrorCode::kLogBufferFull: return "log_buffer_full";
    case ErrorCode::kLogStorage: return "log_storage";
    case ErrorCode::kConfigInvalid: return "config_invalid";
    case ErrorCode::kLidarMalformed: return "lidar_malformed";
    case ErrorCode::kMavlinkMalformed: return "mavlink_malformed";
    case ErrorCode::kLinkLost: return "link_lost";
    case ErrorCode::kMapOverCap: return "map_over_cap";
    case ErrorCode::kPlannerFailed: return "planner_failed";
    case ErrorCode::kDetectorUnavailable: return "detector_unavailable";
    case ErrorCode::kInternal: return "internal";
    case ErrorCode::kCount: break;
  }
  return "unknown";
}

ErrorRegistry& errors() {
  static ErrorRegistry registry;
  return registry;
}

}  // namespace gatsbi::exec
