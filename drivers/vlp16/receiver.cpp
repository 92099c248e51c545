#include "drivers/vlp16/receiver.hpp"

#include <span>

namespace gatsbi::vlp16 {

const char* toString(RxDrop reason) {
  switch (reason) {
    case RxDrop::kWrongSize: return "wrong_size";
    case RxDrop::kBadDataPacket: return "bad_data_packet";
    case RxDrop::kBadPositionPacket: return "bad_position_packet";
  }
  return "unknown";
}

std::uint64_t ReceiverCounters::droppedTotal() const {
  std::uint64_t n = 0;
  for (const auto d : dropped) n += d;
  return n;
}

Vlp16Receiver::Vlp16Receiver(const ReceiverConfig& config, exec::Datagram& data,
                             exec::Datagram* position, ScanSink& sink, const PoseSource* poses,
                             PositionSink* position_sink)
    : config_(config),
      data_(data),
      position_(position),
      position_sink_(position_sink),
      counting_sink_(sink, counters_.scans),
      decoder_(config.decode),
      assembler_(config.scan, counting_sink_, poses) {}

PollResult Vlp16Receiver::poll(exec::Budget* budget) {
  ++counters_.polls;
  PollResult result;
  newest_valid_ = false;
  bool early = false;
  if (position_ != nullptr) {
    result.position_datagrams = drain(*position_, config_.max_position_per_poll, budget, early);
  }
  bool data_early = false;
  if (!early) {
    result.data_datagrams = drain(data_, config_.max_data_per_poll, budget, data_early);
  }
  result.more_pending = early || data_early;
  result.newest_valid = newest_valid_;
  result.newest_end_us = newest_end_us_;
  return result;
}

std::size_t Vlp16Receiver::drain(exec::Datagram& from, std::size_t limit, exec::Budget* budget,
                                 bool& stopped_early) {
  std::size_t got = 0;
  // Every receive() call, including failed ones, counts towards the bound, so a socket that keeps
  // failing cannot hold the task either.
  for (std::size_t attempt = 0; attempt < limit; ++attempt) {
    if (budget != nullptr && attempt > 0 && attempt % kBudgetCheckInterval == 0 &&
        budget->exhausted()) {
      ++counters_.budget_stops;
      stopped_early = true;
      return got;
    }
    const exec::IoResult r = from.receive(buffer_);
    switch (r.status) {
      case exec::IoStatus::kOk:
        ++got;
        ++counters_.datagrams;
        if (budget != nullptr) budget->charge();
        handle(r.bytes);
        break;
      case exec::IoStatus::kWouldBlock:
        return got;
      case exec::IoStatus::kClosed:
        ++counters_.io_closed;
        return got;
      case exec::IoStatus::kError:
        ++counters_.io_errors;
        break;
    }
  }
  ++counters_.bound_reached;
  stopped_early = true;
  return got;
}

void Vlp16Receiver::handle(std::size_t bytes) {
  const std::span<const std::uint8_t> payload(buffer_.data(), bytes);
  if (bytes == kDataPacketBytes) {
    const DecodeResult d = decoder_.decode(payload, points_);
    if (d.error != PacketError::kNone) {
      ++counters_.dropped[static_cast<std::size_t>(RxDrop::kBadDataPacket)];
      return;
    }
    ++counters_.data_packets;
    counters_.points += d.point_count;
    assembler_.addPoints(std::span<const Point>(points_.data(), d.point_count));
    // On the scans' scale: past the top of the hour the packet's own time starts again at 0, the
    // scans' goes on (the assembler has just seen this packet's points, wrap included).
    newest_valid_ = true;
    newest_end_us_ = static_cast<double>(d.timestamp_us) + firingOffset_us(d.return_mode, kBlocksPerPacket - 1, kChannelsPerBlock - 1) +
                     assembler_.hourBaseUs();
    return;
  }
  if (bytes == kPositionPacketBytes) {
    if (position_decoder_.decode(payload, position_scratch_) != PositionError::kNone) {
      ++counters_.dropped[static_cast<std::size_t>(RxDrop::kBadPositionPacket)];
      return;
    }
    last_position_ = position_scratch_;
    ++counters_.position_packets;
    if (position_sink_ != nullptr) position_sink_->onPosition(last_position_);
    return;
  }
  ++counters_.dropped[static_cast<std::size_t>(RxDrop::kWrongSize)];
}

void Vlp16Receiver::flush() { assembler_.flush(); }

}  // namespace gatsbi::vlp16
