#pragma once
// SITL label side channel: the VLP-16 emulator hands out a label for every channel of every packet
// beside the packet bytes (the real sensor has none). The runner files them here keyed by the
// packet's timestamp (µs past the hour, as in the packet); the flight map sink asks for the class of
// each decoded point through firmware::PointLabels, and we find its packet (the latest timestamp ≤
// the point's firing time, modulo the hour) and its channel (block and firing sequence from the time
// offset inside the packet, laser from the point's laser id): labels[block · 32 + sequence · 16 + laser].
// Entries older than kKeepUs behind the newest are dropped.
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <map>
#include <span>

#include "core/map/voxel.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "firmware/map_integrate.hpp"
#include "tools/sitl/world/lidar.hpp"

namespace gatsbi::sitl {

class LabelSideChannel final : public firmware::PointLabels {
 public:
  static constexpr double kHourUs = 3.6e9;
  static constexpr std::int64_t kKeepUs = 3'000'000;

  explicit LabelSideChannel(std::int64_t hour_offset_us = 0) : hour_offset_us_(hour_offset_us) {}

  void push(const Vlp16Packet& p) {
    const auto key = static_cast<std::int64_t>(std::llround(
        std::fmod(p.sim_time_us + static_cast<double>(hour_offset_us_), kHourUs)));
    cached_valid_ = false;  // erasing below may take the cached entry
    labels_[key] = p.labels;
    while (!labels_.empty() && labels_.begin()->first < key - kKeepUs) labels_.erase(labels_.begin());
    if (!labels_.empty() && labels_.rbegin()->first > key + kKeepUs) labels_.clear(), labels_[key] = p.labels;  // hour wrap
  }

  void classify(std::span<const vlp16::Point> points, std::span<map::PointClass> out) override {
    for (std::size_t i = 0; i < points.size(); ++i) {
      out[i] = map::PointClass::kUnknown;
      const double t = std::fmod(points[i].time_us, kHourUs);
      // The packet: the latest key <= floor(t + 1e-3). Points come packet by packet, so the one
      // found for the previous point is tried first (the same entry the search would find).
      const auto at = static_cast<std::int64_t>(std::floor(t + 1e-3));
      Entries::const_iterator it;
      if (cached_valid_ && cached_->first <= at && (std::next(cached_) == labels_.end() || std::next(cached_)->first > at)) {
        it = cached_;
      } else {
        it = labels_.upper_bound(at);
        if (it == labels_.begin()) { ++misses_; continue; }
        --it;
        cached_ = it;
        cached_valid_ = true;
      }
      const double dt = t - static_cast<double>(it->first);
      const int block = static_cast<int>(std::floor(dt / vlp16::kBlockSpan_us + 1e-6));
      if (block < 0 || block >= static_cast<int>(vlp16::kBlocksPerPacket)) { ++misses_; continue; }
      const double rem = dt - block * vlp16::kBlockSpan_us;
      const int sequence = rem >= vlp16::kBlockSpan_us / 2 - 0.5 ? 1 : 0;
      const std::size_t index = static_cast<std::size_t>(block) * 32 + sequence * 16 + (points[i].laser_id & 15);
      switch (it->second[index]) {
        case SurfaceTag::kInfrastructure: out[i] = map::PointClass::kInfrastructure; break;
        case SurfaceTag::kObstacle: out[i] = map::PointClass::kObstacle; break;
        default: ++misses_; break;
      }
      ++looked_up_;
    }
  }
  std::uint64_t lookedUp() const { return looked_up_; }
  std::uint64_t misses() const { return misses_; }

 private:
  std::int64_t hour_offset_us_;
  using Entries = std::map<std::int64_t, std::array<SurfaceTag, vlp16::kPointsPerPacket>>;
  Entries labels_;
  Entries::const_iterator cached_;
  bool cached_valid_ = false;
  std::uint64_t looked_up_ = 0;
  std::uint64_t misses_ = 0;
};

}  // namespace gatsbi::sitl
