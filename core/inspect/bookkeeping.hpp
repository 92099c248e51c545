#pragma once
// Inspection bookkeeping: from the pictures actually taken (camera position, optical axis, time,
// image id) mark the faces THE rule says they inspect (map.markFacesInspected: BN -> BI once any
// face of a voxel is) and keep one record per inspected face (the first picture that inspected it):
// capture index, pose, time, distance, angle — what faces.csv reports.
//
// Per capture: the infrastructure voxels (BN and BI) with a face exposed under the CONTRACT's rule
// (neighbour not occupied) inside the box of half-size view.max_m + r around the camera; every face
// not yet inspected is tested with checkFaceView against the map (unknown space blocks by default:
// the book never claims a view the map cannot confirm). Captures are numbered 0, 1, 2, ... in the
// order given: call once per row of captures.csv, in order.
// Memory: records, the record index and the query buffer are allocated at construction; nothing
// after. A full record table still marks the map (the planner must not revisit) and counts the loss.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/exec/budget.hpp"
#include "core/inspect/view.hpp"
#include "core/map/semantic_map.hpp"

namespace gatsbi::inspect {

struct Capture {
  double t_s = 0.0;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_enu = Eigen::Vector3d::UnitX();  // optical axis (need not be unit)
  std::uint32_t image_id = 0;
};

struct FaceRecord {
  FaceRef face;
  std::int32_t capture_index = -1;
  std::uint32_t image_id = 0;
  double t_s = 0.0;
  Eigen::Vector3d camera_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_enu = Eigen::Vector3d::UnitX();
  double distance_m = 0.0;
  double angle_deg = 0.0;  // between the face normal and p - c (faces.csv's angle_deg)
};

struct BookConfig {
  ViewModel view;
  double resolution_m = 1.0;
  UnknownSpace unknown = UnknownSpace::kBlocks;
  std::size_t max_records = 1 << 16;
  std::size_t max_query_voxels = 1 << 14;  // infrastructure voxels examined per capture
};

enum class CaptureStatus : std::uint8_t {
  kOk = 0,
  kBadInput,           // non-finite pose or zero axis: counted, nothing marked (index still used)
  kResolutionMismatch, // the map's resolution differs from the book's
  kTruncated,          // more voxels near the camera than max_query_voxels: some faces not tested
};

struct CaptureResult {
  CaptureStatus status = CaptureStatus::kOk;
  std::int32_t capture_index = -1;
  std::uint32_t faces_tested = 0;
  std::uint32_t faces_inspected = 0;   // newly inspected faces
  std::uint32_t voxels_inspected = 0;  // voxels that went BN -> BI
};

struct BookCounters {
  std::uint64_t captures = 0;
  std::uint64_t bad_captures = 0;
  std::uint64_t truncated_captures = 0;
  std::uint64_t faces_tested = 0;
  std::uint64_t faces_inspected = 0;
  std::uint64_t voxels_inspected = 0;
  std::uint64_t record_overflow = 0;   // faces marked in the map without a record (table full)
  std::uint64_t mark_failures = 0;     // map.markFacesInspected refused (memory)
};

class InspectionBook {
 public:
  explicit InspectionBook(const BookConfig& config);

  CaptureResult processCapture(map::SemanticMap& map, const Capture& capture);
  // Processes captures[next..] until done or the budget is spent (one capture at least); returns
  // how many were processed. Work: one unit per face tested.
  std::size_t processCaptures(map::SemanticMap& map, std::span<const Capture> captures, exec::Budget& budget);

  std::span<const FaceRecord> records() const { return {records_.data(), record_n_}; }
  const FaceRecord* find(const FaceRef& face) const;
  std::int32_t captureCount() const { return next_capture_; }
  const BookCounters& counters() const { return counters_; }
  // Forgets every record (the map keeps its marks).
  void clear();

 private:
  static std::uint64_t faceKey(const FaceRef& f);
  std::size_t slotOf(std::uint64_t key) const;

  BookConfig config_;
  std::vector<FaceRecord> records_;
  std::size_t record_n_ = 0;
  std::vector<std::uint64_t> keys_;      // open addressing: face key per slot
  std::vector<std::int32_t> slots_;      // record index per slot, -1 empty
  std::size_t mask_ = 0;
  std::vector<map::InfraVoxel> query_;
  std::int32_t next_capture_ = 0;
  BookCounters counters_;
};

}  // namespace gatsbi::inspect
