#pragma once
// The interface between the flight side of a mission (firmware's mission executive: arming,
// take-off, setpoints, camera) and whatever decides where to go (the GATSBI loop, the frontier
// baseline, a precomputed route). Platform-free: poses come in, legs go out.
//
// Protocol, every mission step while airborne in the inspection phase:
//   - the executive has no leg: it calls nextLeg(); kLeg fills `out` (fly it), kWait means
//     "hold where you are, still thinking", kFinished means "nothing left: go home and land"
//     (a source that has already brought the vehicle home says so in homeReached()).
//   - on arrival at a stop with capture set, once settled, the executive triggers the camera and
//     calls onCapture() with the pose it took the picture from.
//   - while a leg is flown, legBlocked() every step: true when the source has found structure
//     mapped across the rest of the leg since it was planned. The executive stops where the
//     vehicle is and calls onLegAborted().
//   - onLegAborted() when a leg could not be flown (link trouble, timeout, blocked); the source
//     replans.
#include <cstdint>

#include <Eigen/Core>

#include "core/mission/route.hpp"

namespace gatsbi::mission {

struct VehicleView {
  double t_s = 0.0;                                  // mission clock
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  double yaw_enu_rad = 0.0;
  Eigen::Vector3d home_enu_m = Eigen::Vector3d::Zero();    // where it armed
  Eigen::Vector3d takeoff_enu_m = Eigen::Vector3d::Zero(); // home + take-off altitude
};

struct CaptureReport {
  std::int32_t index = 0;  // 0, 1, 2, ... in trigger order
  double t_s = 0.0;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_enu = Eigen::Vector3d::UnitX();  // unit optical axis
  double yaw_enu_rad = 0.0;
  double gimbal_pitch_rad = 0.0;
};

enum class LegRequest : std::uint8_t { kLeg = 0, kWait, kFinished };

class LegSource {
 public:
  virtual ~LegSource() = default;
  // Every mission step while airborne: where the vehicle is.
  virtual void observe(const VehicleView& vehicle) { (void)vehicle; }
  virtual LegRequest nextLeg(const VehicleView& vehicle, Leg& out) = 0;
  virtual void onCapture(const CaptureReport& capture) = 0;
  virtual void onLegAborted(const VehicleView& vehicle) { (void)vehicle; }
  virtual bool legBlocked() const { return false; }
  // True when the last leg handed out ended at the take-off point (the executive then lands
  // there instead of asking the autopilot to return).
  virtual bool homeReached() const { return false; }
};

// A precomputed Route served leg by leg (SITL baselines). The route's first leg starts at the
// take-off point; the executive hands legs out in order and lands after the last one.
class RouteSource final : public LegSource {
 public:
  explicit RouteSource(const Route& route) : route_(route) {}
  LegRequest nextLeg(const VehicleView& vehicle, Leg& out) override;
  void onCapture(const CaptureReport&) override { ++captures_; }
  bool homeReached() const override { return next_ >= route_.legs.size() && ends_home_; }
  std::size_t legsServed() const { return next_; }
  std::size_t captures() const { return captures_; }
  std::size_t truncatedLegs() const { return truncated_; }

 private:
  const Route& route_;
  std::size_t next_ = 0;
  std::size_t captures_ = 0;
  std::size_t truncated_ = 0;
  bool ends_home_ = false;
};

}  // namespace gatsbi::mission
