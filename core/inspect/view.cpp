#include "core/inspect/view.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::inspect {
namespace {
// Angle between two non-zero vectors; atan2 keeps small angles accurate (acos does not).
double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }
// The face's cone angle of a camera at v (= position - face centre, |v| = distance_m): the one
// definition checkViewGeometry and withinBandAndCone share.
double coneAngleRad(const FaceRef& face, const Eigen::Vector3d& v, double distance_m) {
  return distance_m > 0 ? angleBetween(faceNormal(face.face), v) : std::numbers::pi;
}
}  // namespace

ViewModel ViewModel::shrunk(double distance_m, double cone_margin_rad, double fov_margin_rad) const {
  ViewModel v = *this;
  v.min_m = min_m + distance_m;
  v.max_m = std::max(v.min_m, max_m - distance_m);
  v.cone_rad = std::max(0.0, cone_rad - cone_margin_rad);
  v.half_fov_rad = std::max(0.0, half_fov_rad - fov_margin_rad);
  return v;
}

const char* faceName(map::Face f) {
  static constexpr const char* kNames[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  const auto i = static_cast<unsigned>(f);
  return i < 6 ? kNames[i] : "?";
}

const char* toString(ViewVerdict v) {
  switch (v) {
    case ViewVerdict::kInspected: return "inspected";
    case ViewVerdict::kTooClose: return "too close";
    case ViewVerdict::kTooFar: return "too far";
    case ViewVerdict::kOutsideCone: return "outside the viewing cone";
    case ViewVerdict::kOutsideFov: return "outside the field of view";
    case ViewVerdict::kOccluded: return "occluded";
    case ViewVerdict::kBadInput: return "bad input";
  }
  return "unknown";
}

bool withinBandAndCone(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& p) {
  if (static_cast<unsigned>(face.face) >= 6) return false;
  const Eigen::Vector3d v = p - faceCentre(face, resolution_m);
  const double distance_m = v.norm();
  if (distance_m < view.min_m || distance_m > view.max_m) return false;
  return !(coneAngleRad(face, v, distance_m) > view.cone_rad);
}

ViewCheck checkViewGeometry(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& p,
                            const Eigen::Vector3d& axis) {
  ViewCheck r;
  if (!view.valid() || !(resolution_m > 0) || !std::isfinite(resolution_m) || !p.allFinite() || !axis.allFinite() ||
      static_cast<unsigned>(face.face) >= 6 || !map::indexInMap(face.voxel)) {
    return r;  // kBadInput
  }
  const Eigen::Vector3d c = faceCentre(face, resolution_m);
  const Eigen::Vector3d v = p - c;
  r.distance_m = v.norm();
  r.cone_angle_rad = coneAngleRad(face, v, r.distance_m);
  const double axis_norm = axis.norm();
  r.axis_angle_rad = (r.distance_m > 0 && axis_norm > 0) ? angleBetween(axis, -v) : std::numbers::pi;
  if (!(axis_norm > 0)) {
    r.verdict = ViewVerdict::kBadInput;
  } else if (r.distance_m < view.min_m) {
    r.verdict = ViewVerdict::kTooClose;
  } else if (r.distance_m > view.max_m) {
    r.verdict = ViewVerdict::kTooFar;
  } else if (r.cone_angle_rad > view.cone_rad) {
    r.verdict = ViewVerdict::kOutsideCone;
  } else if (r.axis_angle_rad > view.half_fov_rad) {
    r.verdict = ViewVerdict::kOutsideFov;
  } else {
    r.verdict = ViewVerdict::kInspected;
  }
  return r;
}

}  // namespace gatsbi::inspect
