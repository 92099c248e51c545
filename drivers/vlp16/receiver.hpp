#pragma once
// The lidar_rx shell: drains the VLP-16's datagram endpoints (data port, optionally the position
// port), feeds the packet decoder and the scan assembler, and hands each finished revolution to a
// ScanSink. It knows exec::Datagram only, so the same code runs on a UdpSocket in flight and on a
// sim::MemoryDatagram in SITL and tests.
//
// Each poll() reads at most max_data_per_poll data datagrams and max_position_per_poll position
// datagrams (and stops earlier when a Budget runs out), so one call has a bounded cost whatever
// arrives. Datagrams are sorted by size, not by the endpoint they came from (the sensor's ports are
// configurable, and a single socket may carry both): 1206 bytes → data decoder, 512 → position
// decoder, anything else → counted as wrong size and dropped.
// No allocation after construction: the datagram buffer and the 384-point scratch live here; the
// assembler claims its scan store in its constructor.
#include <array>
#include <cstddef>
#include <cstdint>

#include "core/exec/budget.hpp"
#include "core/exec/io.hpp"
#include "core/exec/scheduler.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/position.hpp"
#include "drivers/vlp16/scan.hpp"

namespace gatsbi::vlp16 {

// Larger than any VLP-16 payload, so an oversize datagram is seen as such rather than truncated
// to a plausible size.
inline constexpr std::size_t kReceiveBufferBytes = 2048;
// 20 µs per packet (README budget) × 100 = the 2 ms lidar_rx budget; at 3× the dual-return rate a
// 10 ms frame brings ~45 packets, so a backlog of about two frames is caught up in one call.
inline constexpr std::size_t kDefaultMaxDataPerPoll = 100;
inline constexpr std::size_t kDefaultMaxPositionPerPoll = 8;  // the sensor sends ~1.5 per second
// LidarRxTask looks at its Budget once every this many datagrams (a clock read each time).
inline constexpr std::size_t kBudgetCheckInterval = 8;

class PositionSink {
 public:
  virtual ~PositionSink() = default;
  virtual void onPosition(const PositionPacket& packet) = 0;
};

struct ReceiverConfig {
  std::size_t max_data_per_poll = kDefaultMaxDataPerPoll;
  std::size_t max_position_per_poll = kDefaultMaxPositionPerPoll;
  DecodeOptions decode{};  // map stream: drop no-return channels, merge identical dual returns
  ScanConfig scan{};
};

// Why a datagram was not turned into points or a fix. Values index ReceiverCounters::dropped.
enum class RxDrop : std::uint8_t {
  kWrongSize = 0,   // neither 1206 nor 512 bytes (or larger than kReceiveBufferBytes)
  kBadDataPacket,   // 1206 bytes the decoder rejected; decoder().counters() says why
  kBadPositionPacket,  // 512 bytes the position decoder rejected; positionDecoder() says why
};
inline constexpr std::size_t kRxDropCount = 3;
const char* toString(RxDrop reason);

struct ReceiverCounters {
  std::uint64_t polls = 0;
  std::uint64_t datagrams = 0;            // everything received, both endpoints
  std::uint64_t data_packets = 0;         // decoded into points
  std::uint64_t position_packets = 0;     // decoded into a fix
  std::array<std::uint64_t, kRxDropCount> dropped{};  // by RxDrop
  std::uint64_t points = 0;               // handed to the assembler
  std::uint64_t scans = 0;                // revolutions handed to the sink (complete or not)
  std::uint64_t io_errors = 0;            // receive() said kError
  std::uint64_t io_closed = 0;            // receive() said kClosed
  std::uint64_t bound_reached = 0;        // polls that stopped at the datagram bound (backlog)
  std::uint64_t budget_stops = 0;         // polls that stopped because the Budget ran out
  std::uint64_t droppedTotal() const;
};

struct PollResult {
  std::size_t data_datagrams = 0;
  std::size_t position_datagrams = 0;
  bool more_pending = false;  // stopped at a bound or the budget, not because the queue was empty
  // The last firing time of the newest data packet this poll decoded, on the scans' unwrapped scale
  // (µs past the hour the stream began in, as Scan times: an hour later past each top of the
  // hour, where the packet's own stamp starts again at 0; mixing the two scales reset firmware's
  // sensor-to-clock offset twice a poll past the hour, see PoseHistory); with the
  // clock read after the poll it bounds the sensor-to-clock offset from above (firmware's
  // PoseHistory keeps the smallest such bound). A packet is at most 1.33 ms old when the next one
  // arrives, so this bound is tighter than a revolution's end, which a 100 Hz task reads up to a
  // whole period late, and at the same phase every revolution when the rates divide.
  bool newest_valid = false;
  double newest_end_us = 0;
};

class Vlp16Receiver {
 public:
  // `position` may be null (no position port). poses may be null (no deskew); position_sink may
  // be null (fixes are decoded and counted only). All must outlive the receiver.
  Vlp16Receiver(const ReceiverConfig& config, exec::Datagram& data, exec::Datagram* position,
                ScanSink& sink, const PoseSource* poses = nullptr,
                PositionSink* position_sink = nullptr);
  Vlp16Receiver(const Vlp16Receiver&) = delete;
  Vlp16Receiver& operator=(const Vlp16Receiver&) = delete;

  // Drains both endpoints up to the configured bounds. With a budget, stops once it is exhausted
  // (checked every kBudgetCheckInterval datagrams).
  PollResult poll(exec::Budget* budget = nullptr);
  // Hands the partial revolution held so far to the sink (end of stream, sensor restart).
  void flush();

  const ReceiverCounters& counters() const { return counters_; }
  const PacketDecoder& decoder() const { return decoder_; }
  const PositionDecoder& positionDecoder() const { return position_decoder_; }
  const ScanAssembler& assembler() const { return assembler_; }
  const PositionPacket& lastPosition() const { return last_position_; }

 private:
  // Counts scans on their way to the caller's sink.
  class CountingSink final : public ScanSink {
   public:
    CountingSink(ScanSink& next, std::uint64_t& scans) : next_(next), scans_(scans) {}
    void onScan(const Scan& scan) override {
      ++scans_;
      next_.onScan(scan);
    }

   private:
    ScanSink& next_;
    std::uint64_t& scans_;
  };

  // Reads up to `limit` datagrams from one endpoint; returns how many, sets stopped_early.
  std::size_t drain(exec::Datagram& from, std::size_t limit, exec::Budget* budget,
                    bool& stopped_early);
  void handle(std::size_t bytes);

  ReceiverConfig config_;
  exec::Datagram& data_;
  exec::Datagram* position_;
  PositionSink* position_sink_;
  ReceiverCounters counters_{};
  bool newest_valid_ = false;  // this poll's newest data packet (PollResult::newest_*)
  double newest_end_us_ = 0;
  CountingSink counting_sink_;
  PacketDecoder decoder_;
  PositionDecoder position_decoder_;
  ScanAssembler assembler_;
  PositionPacket last_position_{};     // the last fix that decoded
  PositionPacket position_scratch_{};  // decoded into first, so a bad packet leaves the last fix
  std::array<std::uint8_t, kReceiveBufferBytes> buffer_{};
  std::array<Point, kPointsPerPacket> points_{};
};

// The scheduler's lidar_rx task (config/schedule.toml: 100 Hz, 2 ms, fixed): one poll per run,
// bounded by the receiver's limits and by the run's Budget.
class LidarRxTask final : public exec::Task {
 public:
  explicit LidarRxTask(Vlp16Receiver& receiver) : receiver_(receiver) {}
  void run(exec::Budget& budget) override { last_ = receiver_.poll(&budget); }
  const PollResult& lastPoll() const { return last_; }
  Vlp16Receiver& receiver() { return receiver_; }

 private:
  Vlp16Receiver& receiver_;
  PollResult last_{};
};

}  // namespace gatsbi::vlp16
