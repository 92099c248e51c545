#include "core/inspect/bookkeeping.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::inspect {

InspectionBook::InspectionBook(const BookConfig& config) : config_(config) {
  records_.resize(config_.max_records);
  std::size_t slots = 16;
  while (slots < 2 * config_.max_records + 1) slots <<= 1;
  keys_.assign(slots, 0);
  slots_.assign(slots, -1);
  mask_ = slots - 1;
  query_.reserve(config_.max_query_voxels);
}

void InspectionBook::clear() {
  record_n_ = 0;
  std::fill(slots_.begin(), slots_.end(), -1);
}

std::uint64_t InspectionBook::faceKey(const FaceRef& f) {
  const std::uint64_t i = static_cast<std::uint16_t>(f.voxel.i + map::kKeyOffset);
  const std::uint64_t j = static_cast<std::uint16_t>(f.voxel.j + map::kKeyOffset);
  const std::uint64_t k = static_cast<std::uint16_t>(f.voxel.k + map::kKeyOffset);
  return (i << 35) | (j << 19) | (k << 3) | static_cast<std::uint64_t>(f.face);
}

std::size_t InspectionBook::slotOf(std::uint64_t key) const {
  std::size_t s = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 17) & mask_;
  while (slots_[s] >= 0 && keys_[s] != key) s = (s + 1) & mask_;
  return s;
}

const FaceRecord* InspectionBook::find(const FaceRef& face) const {
  const std::size_t s = slotOf(faceKey(face));
  return slots_[s] >= 0 ? &records_[static_cast<std::size_t>(slots_[s])] : nullptr;
}

CaptureResult InspectionBook::processCapture(map::SemanticMap& map, const Capture& capture) {
  CaptureResult r;
  r.capture_index = next_capture_++;
  ++counters_.captures;
  if (std::fabs(map.resolutionM() - config_.resolution_m) > 1e-9 * config_.resolution_m) {
    r.status = CaptureStatus::kResolutionMismatch;
    ++counters_.bad_captures;
    return r;
  }
  if (!capture.position_enu_m.allFinite() || !capture.axis_enu.allFinite() || !(capture.axis_enu.norm() > 0) || !config_.view.valid()) {
    r.status = CaptureStatus::kBadInput;
    ++counters_.bad_captures;
    return r;
  }
  const double reach = config_.view.max_m + config_.resolution_m;
  map::InfraQuery q;
  q.uninspected_only = false;
  q.require_exposed = true;
  q.exposure = map::FaceExposure::kNeighbourNotOccupied;
  q.region_enu_m = map::AabbEnu{capture.position_enu_m - Eigen::Vector3d::Constant(reach), capture.position_enu_m + Eigen::Vector3d::Constant(reach)};
  q.max_voxels = config_.max_query_voxels;
  query_.clear();
  const std::size_t got = map.infrastructureVoxels(q, query_);
  if (got >= config_.max_query_voxels) {
    r.status = CaptureStatus::kTruncated;
    ++counters_.truncated_captures;
  }
  const MapOccupancy occupied(map, config_.unknown);
  for (const map::InfraVoxel& iv : query_) {
    std::uint8_t mask = 0;
    for (int f = 0; f < 6; ++f) {
      const std::uint8_t bit = static_cast<std::uint8_t>(1u << f);
      if (!(iv.exposed_faces & bit) || (iv.inspected_faces & bit)) continue;
      const FaceRef face{iv.index, static_cast<map::Face>(f)};
      ++r.faces_tested;
      const ViewCheck chk = checkFaceView(config_.view, config_.resolution_m, face, capture.position_enu_m, capture.axis_enu, occupied);
      if (!chk.inspected()) continue;
      mask |= bit;
      ++r.faces_inspected;
      const std::uint64_t key = faceKey(face);
      const std::size_t s = slotOf(key);
      if (slots_[s] >= 0) continue;  // recorded before (the map had lost the mark): keep the first
      if (record_n_ >= records_.size()) {
        ++counters_.record_overflow;
        continue;
      }
      FaceRecord& rec = records_[record_n_];
      rec.face = face;
      rec.capture_index = r.capture_index;
      rec.image_id = capture.image_id;
      rec.t_s = capture.t_s;
      rec.camera_enu_m = capture.position_enu_m;
      rec.axis_enu = capture.axis_enu;
      rec.distance_m = chk.distance_m;
      rec.angle_deg = radToDeg(chk.cone_angle_rad);
      keys_[s] = key;
      slots_[s] = static_cast<std::int32_t>(record_n_++);
    }
    if (mask == 0) continue;
    const bool was_bn = iv.inspected_faces == 0;
    const map::MarkResult m = map.markFacesInspected(iv.index, mask);
    if (m == map::MarkResult::kMarked) {
      if (was_bn) ++r.voxels_inspected;
    } else if (m != map::MarkResult::kNoChange) {
      ++counters_.mark_failures;
    }
  }
  counters_.faces_tested += r.faces_tested;
  counters_.faces_inspected += r.faces_inspected;
  counters_.voxels_inspected += r.voxels_inspected;
  return r;
}

std::size_t InspectionBook::processCaptures(map::SemanticMap& map, std::span<const Capture> captures, exec::Budget& budget) {
  std::size_t n = 0;
  for (const Capture& c : captures) {
    if (n > 0 && budget.exhausted()) break;
    const CaptureResult r = processCapture(map, c);
    budget.charge(r.faces_tested + 1);
    ++n;
  }
  return n;
}

}  // namespace gatsbi::inspect
