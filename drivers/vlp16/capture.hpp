#pragma once
// A recorded VLP-16 stream held in memory: either a pcap file or a raw dump of concatenated
// 1206-byte data payloads. Yields the UDP payloads in order; the caller sorts them by size into
// data packets (1206) and position packets (512), which is what the sensor's ports carry.
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/vlp16/pcap.hpp"

namespace gatsbi::vlp16 {

inline constexpr std::uint16_t kDefaultDataPort = 2368;
inline constexpr std::uint16_t kDefaultPositionPort = 8308;

enum class CaptureFormat : std::uint8_t { kPcap, kRawPayloads };

enum class CaptureError : std::uint8_t {
  kNone = 0,
  kEndOfCapture,
  kNotOpen,
  kEmpty,          // zero bytes
  kNotACapture,    // not pcap, and the size is not a multiple of 1206
  kPcap,           // the pcap reader failed; pcapError() says how
};

struct CapturePayload {
  std::span<const std::uint8_t> bytes;  // points into the file bytes
  std::uint16_t src_port = 0, dst_port = 0;  // raw dumps report the default data port
  std::int64_t capture_time_ns = 0;          // 0 for raw dumps
  std::size_t index = 0;                     // record (pcap) or payload (raw) number, 0-based
};

class CaptureReader {
 public:
  CaptureError open(std::span<const std::uint8_t> file);
  CaptureError next(CapturePayload& out);
  CaptureFormat format() const { return format_; }
  PcapError pcapError() const { return pcap_error_; }
  const PcapReader& pcap() const { return pcap_; }
  // One line (no newline) saying what is wrong and where; empty when nothing is.
  void describeError(char* buffer, std::size_t capacity) const;

 private:
  std::span<const std::uint8_t> file_;
  CaptureFormat format_ = CaptureFormat::kRawPayloads;
  CaptureError state_ = CaptureError::kNotOpen;
  PcapError pcap_error_ = PcapError::kNone;
  PcapReader pcap_;
  std::size_t raw_index_ = 0;
};

}  // namespace gatsbi::vlp16
