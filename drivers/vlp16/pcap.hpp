#pragma once
// Reader for classic libpcap capture files held in memory (both byte orders, µs and ns
// timestamps), yielding the UDP/IPv4 datagrams it contains. Link types: Ethernet (with up to two
// VLAN tags), Linux cooked v1 and v2, raw IPv4, BSD loopback. Everything else in the capture
// (ARP, IPv6, TCP, fragments) is skipped and counted. Structural damage to the file (bad header,
// truncated record) is an error value; the reader never reads outside the given bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::vlp16 {

inline constexpr std::size_t kPcapFileHeaderBytes = 24;
inline constexpr std::size_t kPcapRecordHeaderBytes = 16;
inline constexpr std::uint32_t kPcapMaxRecordBytes = 262144;  // libpcap's largest snapshot length

inline constexpr std::uint32_t kLinkTypeNull = 0;
inline constexpr std::uint32_t kLinkTypeEthernet = 1;
inline constexpr std::uint32_t kLinkTypeRaw = 101;
inline constexpr std::uint32_t kLinkTypeLinuxSll = 113;
inline constexpr std::uint32_t kLinkTypeIpv4 = 228;
inline constexpr std::uint32_t kLinkTypeLinuxSll2 = 276;

enum class PcapError : std::uint8_t {
  kNone = 0,
  kEndOfCapture,           // not an error: every record was read
  kNotOpen,
  kFileTooShort,           // shorter than the 24-byte file header
  kPcapNgUnsupported,      // a pcapng file; convert with `editcap -F pcap`
  kBadMagic,
  kUnsupportedVersion,
  kUnsupportedLinkType,
  kTruncatedRecordHeader,
  kTruncatedRecordData,
  kRecordTooLong,          // captured length above the snapshot limit
};
const char* toString(PcapError error);

// Frames inside a well-formed file that are not UDP/IPv4 datagrams.
enum class FrameSkip : std::uint8_t {
  kShortLinkHeader = 0,
  kNotIpv4,
  kBadIpv4Header,
  kIpv4Fragment,
  kNotUdp,
  kBadUdpHeader,
};
inline constexpr std::size_t kFrameSkipCount = 6;
const char* toString(FrameSkip skip);

struct PcapFileInfo {
  bool byte_swapped = false;      // file written on a machine of the other endianness
  bool nanosecond = false;        // timestamps in ns instead of µs
  std::uint16_t version_major = 0, version_minor = 0;
  std::uint32_t snap_length = 0;
  std::uint32_t link_type = 0;
};

struct UdpDatagram {
  std::span<const std::uint8_t> payload;  // points into the file bytes
  std::uint32_t src_ip = 0, dst_ip = 0;   // host order
  std::uint16_t src_port = 0, dst_port = 0;
  std::int64_t capture_time_ns = 0;       // capture host's clock, from the record header
  std::size_t record_index = 0;           // 0-based record number in the file
};

struct PcapCounters {
  std::uint64_t records = 0;
  std::uint64_t udp_datagrams = 0;
  std::array<std::uint64_t, kFrameSkipCount> skipped{};
  std::uint64_t skippedTotal() const;
};

class PcapReader {
 public:
  // Reads the file header. The bytes must outlive the reader and every datagram it returns.
  PcapError open(std::span<const std::uint8_t> file);
  // kNone with `out` filled, kEndOfCapture after the last record, or a (sticky) error.
  PcapError next(UdpDatagram& out);
  const PcapFileInfo& info() const { return info_; }
  const PcapCounters& counters() const { return counters_; }
  std::size_t offset() const { return offset_; }  // byte offset of the next record (or the error)

 private:
  std::uint32_t load32(const std::uint8_t* p) const;
  bool extractUdp(std::span<const std::uint8_t> frame, UdpDatagram& out);

  std::span<const std::uint8_t> file_;
  PcapFileInfo info_;
  PcapCounters counters_;
  std::size_t offset_ = 0;
  std::size_t record_index_ = 0;
  PcapError state_ = PcapError::kNotOpen;
};

// True when the bytes start like a pcap or pcapng file (used to tell them from raw payload dumps).
bool looksLikePcap(std::span<const std::uint8_t> file);

}  // namespace gatsbi::vlp16
