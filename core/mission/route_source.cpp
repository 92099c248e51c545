#include "core/mission/leg_source.hpp"

namespace gatsbi::mission {

LegRequest RouteSource::nextLeg(const VehicleView& vehicle, Leg& out) {
  if (next_ >= route_.legs.size()) return LegRequest::kFinished;
  const RouteLeg& leg = route_.legs[next_++];
  out.point_count = 0;
  out.push(vehicle.position_enu_m);  // from where the vehicle really is
  // Points that fit; a longer path keeps its end (counted).
  const std::size_t n = leg.path_enu_m.size();
  const std::size_t room = static_cast<std::size_t>(kMaxLegPoints) - 1;
  const std::size_t first = n > room ? n - room : 1;
  if (n > room) ++truncated_;
  for (std::size_t i = n > 1 ? first : 0; i < n; ++i) out.push(leg.path_enu_m[i]);
  if (out.point_count < 2) out.push(leg.stop.position_enu_m);
  out.stop = leg.stop;
  ends_home_ = (leg.stop.position_enu_m - vehicle.takeoff_enu_m).norm() < 1.0 && !leg.stop.capture;
  return LegRequest::kLeg;
}

}  // namespace gatsbi::mission
