#pragma once
// The inspect module's settings from the typed configuration (core/config/params.hpp). Header-only
// (no link dependency on gatsbi_config): it only reads the plain structs.
#include "core/config/params.hpp"
#include "core/inspect/bookkeeping.hpp"
#include "core/inspect/camera.hpp"
#include "core/inspect/view.hpp"
#include "core/inspect/viewpoints.hpp"

namespace gatsbi::inspect {

inline ViewModel viewFromParams(const config::Params::View& v) { return ViewModel::fromDegrees(v.cone_deg, v.min_m, v.max_m, v.half_fov_deg); }

inline CameraModel cameraFromParams(const config::Params::Camera& c) {
  CameraModel m;
  switch (c.mount) {
    case config::CameraMount::kForward: m.mount = Mount::kForward; break;
    case config::CameraMount::kGimbal: m.mount = Mount::kGimbal; break;
    case config::CameraMount::kUp: m.mount = Mount::kUp; break;
    case config::CameraMount::kDown: m.mount = Mount::kDown; break;
  }
  m.pitch_rad = degToRad(c.pitch_deg);
  m.pitch_min_rad = degToRad(c.pitch_min_deg);
  m.pitch_max_rad = degToRad(c.pitch_max_deg);
  return m;
}

inline CandidateConfig candidateConfigFromParams(const config::Params& p) {
  CandidateConfig c;
  c.resolution_m = p.map.resolution_m;
  c.view = viewFromParams(p.view);
  c.camera = cameraFromParams(p.camera);
  c.clearance_m = p.vehicle.radius_m + p.vehicle.safety_margin_m;
  c.reach_clearance_m = p.vehicle.radius_m + p.vehicle.reach_margin_m;
  c.max_per_face = static_cast<std::int32_t>(p.planner.max_viewpoints_per_face);
  c.half_voxel_fallback = p.planner.half_voxel_viewpoints;
  c.polar_fallback = p.planner.polar_viewpoints;
  c.margin_distance_m = p.planner.pose_margin_m;
  c.margin_cone_rad = degToRad(p.planner.pose_margin_deg);
  c.margin_fov_rad = degToRad(p.planner.pose_margin_deg);
  return c;
}

inline BookConfig bookConfigFromParams(const config::Params& p) {
  BookConfig b;
  b.view = viewFromParams(p.view);
  b.resolution_m = p.map.resolution_m;
  return b;
}

}  // namespace gatsbi::inspect
