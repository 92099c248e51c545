#include "drivers/vlp16/pcap.hpp"

#include "drivers/vlp16/bytes.hpp"

namespace gatsbi::vlp16 {
namespace {
constexpr std::uint32_t kMagicMicro = 0xA1B2C3D4;
constexpr std::uint32_t kMagicNano = 0xA1B23C4D;
constexpr std::uint32_t kMagicMicroSwapped = 0xD4C3B2A1;
constexpr std::uint32_t kMagicNanoSwapped = 0x4D3CB2A1;
constexpr std::uint32_t kPcapNgBlockType = 0x0A0D0D0A;

constexpr std::size_t kEthernetHeaderBytes = 14;
constexpr std::size_t kVlanTagBytes = 4;
constexpr std::size_t kMaxVlanTags = 2;
constexpr std::size_t kSllHeaderBytes = 16;
constexpr std::size_t kSll2HeaderBytes = 20;
constexpr std::size_t kNullHeaderBytes = 4;
constexpr std::size_t kIpv4MinHeaderBytes = 20;
constexpr std::size_t kUdpHeaderBytes = 8;
constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint16_t kEtherTypeVlan = 0x8100;
constexpr std::uint16_t kEtherTypeQinQ = 0x88A8;
constexpr std::uint8_t kIpProtocolUdp = 17;
constexpr std::uint32_t kBsdAfInet = 2;

std::uint32_t swap32(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xFF00u) | ((v << 8) & 0xFF0000u) | (v << 24);
}
}  // namespace

const char* toString(PcapError error) {
  switch (error) {
    case PcapError::kNone: return "none";
    case PcapError::kEndOfCapture: return "end of capture";
    case PcapError::kNotOpen: return "reader not opened";
    case PcapError::kFileTooShort: return "file shorter than a pcap header";
    case PcapError::kPcapNgUnsupported: return "pcapng is not supported (convert with editcap -F pcap)";
    case PcapError::kBadMagic: return "not a pcap file (bad magic number)";
    case PcapError::kUnsupportedVersion: return "unsupported pcap version";
    case PcapError::kUnsupportedLinkType: return "unsupported pcap link type";
    case PcapError::kTruncatedRecordHeader: return "truncated pcap record header";
    case PcapError::kTruncatedRecordData: return "truncated pcap record data";
    case PcapError::kRecordTooLong: return "pcap record longer than the snapshot limit";
  }
  return "unknown";
}

const char* toString(FrameSkip skip) {
  switch (skip) {
    case FrameSkip::kShortLinkHeader: return "short_link_header";
    case FrameSkip::kNotIpv4: return "not_ipv4";
    case FrameSkip::kBadIpv4Header: return "bad_ipv4_header";
    case FrameSkip::kIpv4Fragment: return "ipv4_fragment";
    case FrameSkip::kNotUdp: return "not_udp";
    case FrameSkip::kBadUdpHeader: return "bad_udp_header";
  }
  return "unknown";
}

std::uint64_t PcapCounters::skippedTotal() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : skipped) total += n;
  return total;
}

bool looksLikePcap(std::span<const std::uint8_t> file) {
  if (file.size() < 4) return false;
  const std::uint32_t magic = bytes::le32(file.data());
  return magic == kMagicMicro || magic == kMagicNano || magic == kMagicMicroSwapped || magic == kMagicNanoSwapped ||
         magic == kPcapNgBlockType;
}

std::uint32_t PcapReader::load32(const std::uint8_t* p) const {
  const std::uint32_t v = bytes::le32(p);
  return info_.byte_swapped ? swap32(v) : v;
}

PcapError PcapReader::open(std::span<const std::uint8_t> file) {
  file_ = file;
  info_ = {};
  counters_ = {};
  offset_ = 0;
  record_index_ = 0;
  state_ = PcapError::kNotOpen;
  if (file.size() >= 4 && bytes::le32(file.data()) == kPcapNgBlockType) return state_ = PcapError::kPcapNgUnsupported;
  if (file.size() < kPcapFileHeaderBytes) return state_ = PcapError::kFileTooShort;
  // The magic is written in the writer's byte order; reading it little-endian tells us which.
  switch (bytes::le32(file.data())) {
    case kMagicMicro: break;
    case kMagicNano: info_.nanosecond = true; break;
    case kMagicMicroSwapped: info_.byte_swapped = true; break;
    case kMagicNanoSwapped: info_.byte_swapped = info_.nanosecond = true; break;
    default: return state_ = PcapError::kBadMagic;
  }
  if (info_.byte_swapped) {
    // Two 16-bit fields, each in the writer's byte order.
    const std::uint8_t* v = file.data() + 4;
    info_.version_major = bytes::be16(v);
    info_.version_minor = bytes::be16(v + 2);
  } else {
    info_.version_major = bytes::le16(file.data() + 4);
    info_.version_minor = bytes::le16(file.data() + 6);
  }
  if (info_.version_major != 2) return state_ = PcapError::kUnsupportedVersion;
  info_.snap_length = load32(file.data() + 16);
  // The upper bits of the link-type word may carry FCS information (pcap-linktype(7)).
  info_.link_type = load32(file.data() + 20) & 0x0FFFFFFFu;
  switch (info_.link_type) {
    case kLinkTypeNull:
    case kLinkTypeEthernet:
    case kLinkTypeRaw:
    case kLinkTypeLinuxSll:
    case kLinkTypeIpv4:
    case kLinkTypeLinuxSll2: break;
    default: return state_ = PcapError::kUnsupportedLinkType;
  }
  offset_ = kPcapFileHeaderBytes;
  return state_ = PcapError::kNone;
}

PcapError PcapReader::next(UdpDatagram& out) {
  while (state_ == PcapError::kNone) {
    if (offset_ == file_.size()) return state_ = PcapError::kEndOfCapture;
    if (file_.size() - offset_ < kPcapRecordHeaderBytes) return state_ = PcapError::kTruncatedRecordHeader;
    const std::uint8_t* header = file_.data() + offset_;
    const std::uint32_t seconds = load32(header);
    const std::uint32_t fraction = load32(header + 4);
    const std::uint32_t captured = load32(header + 8);
    if (captured > kPcapMaxRecordBytes) return state_ = PcapError::kRecordTooLong;
    if (file_.size() - offset_ - kPcapRecordHeaderBytes < captured) return state_ = PcapError::kTruncatedRecordData;
    const std::span<const std::uint8_t> frame = file_.subspan(offset_ + kPcapRecordHeaderBytes, captured);
    offset_ += kPcapRecordHeaderBytes + captured;
    ++counters_.records;
    const std::size_t index = record_index_++;
    if (extractUdp(frame, out)) {
      out.capture_time_ns = static_cast<std::int64_t>(seconds) * 1'000'000'000 +
                            static_cast<std::int64_t>(fraction) * (info_.nanosecond ? 1 : 1000);
      out.record_index = index;
      ++counters_.udp_datagrams;
      return PcapError::kNone;
    }
  }
  return state_;
}

bool PcapReader::extractUdp(std::span<const std::uint8_t> frame, UdpDatagram& out) {
  auto skip = [this](FrameSkip why) {
    ++counters_.skipped[static_cast<std::size_t>(why)];
    return false;
  };
  std::size_t ip_at = 0;
  switch (info_.link_type) {
    case kLinkTypeEthernet: {
      if (frame.size() < kEthernetHeaderBytes) return skip(FrameSkip::kShortLinkHeader);
      std::size_t type_at = 12;
      std::uint16_t ether_type = bytes::be16(frame.data() + type_at);
      for (std::size_t tags = 0; (ether_type == kEtherTypeVlan || ether_type == kEtherTypeQinQ) && tags < kMaxVlanTags; ++tags) {
        type_at += kVlanTagBytes;
        if (frame.size() < type_at + 2) return skip(FrameSkip::kShortLinkHeader);
        ether_type = bytes::be16(frame.data() + type_at);
      }
      if (ether_type != kEtherTypeIpv4) return skip(FrameSkip::kNotIpv4);
      ip_at = type_at + 2;
      break;
    }
    case kLinkTypeLinuxSll:
      if (frame.size() < kSllHeaderBytes) return skip(FrameSkip::kShortLinkHeader);
      if (bytes::be16(frame.data() + 14) != kEtherTypeIpv4) return skip(FrameSkip::kNotIpv4);
      ip_at = kSllHeaderBytes;
      break;
    case kLinkTypeLinuxSll2:
      if (frame.size() < kSll2HeaderBytes) return skip(FrameSkip::kShortLinkHeader);
      if (bytes::be16(frame.data()) != kEtherTypeIpv4) return skip(FrameSkip::kNotIpv4);
      ip_at = kSll2HeaderBytes;
      break;
    case kLinkTypeNull: {
      if (frame.size() < kNullHeaderBytes) return skip(FrameSkip::kShortLinkHeader);
      // The address family is in the capturing host's byte order; accept either.
      const std::uint32_t family = bytes::le32(frame.data());
      if (family != kBsdAfInet && swap32(family) != kBsdAfInet) return skip(FrameSkip::kNotIpv4);
      ip_at = kNullHeaderBytes;
      break;
    }
    default:  // raw IP
      ip_at = 0;
      break;
  }

  const std::span<const std::uint8_t> ip = frame.subspan(ip_at);
  if (ip.empty() || (ip[0] >> 4) != 4) return skip(FrameSkip::kNotIpv4);
  if (ip.size() < kIpv4MinHeaderBytes) return skip(FrameSkip::kBadIpv4Header);
  const std::size_t header_bytes = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
  std::size_t total_bytes = bytes::be16(ip.data() + 2);
  if (total_bytes == 0) total_bytes = ip.size();  // segmentation offload writes 0
  // Ethernet pads short frames and may keep the FCS, so the frame can be longer than the packet.
  if (header_bytes < kIpv4MinHeaderBytes || total_bytes < header_bytes || total_bytes > ip.size()) {
    return skip(FrameSkip::kBadIpv4Header);
  }
  const std::uint16_t fragment = bytes::be16(ip.data() + 6);
  if ((fragment & 0x3FFF) != 0) return skip(FrameSkip::kIpv4Fragment);  // MF flag or an offset
  if (ip[9] != kIpProtocolUdp) return skip(FrameSkip::kNotUdp);
  const std::span<const std::uint8_t> udp = ip.subspan(header_bytes, total_bytes - header_bytes);
  if (udp.size() < kUdpHeaderBytes) return skip(FrameSkip::kBadUdpHeader);
  const std::size_t udp_length = bytes::be16(udp.data() + 4);
  if (udp_length < kUdpHeaderBytes || udp_length > udp.size()) return skip(FrameSkip::kBadUdpHeader);

  out.src_ip = bytes::be32(ip.data() + 12);
  out.dst_ip = bytes::be32(ip.data() + 16);
  out.src_port = bytes::be16(udp.data());
  out.dst_port = bytes::be16(udp.data() + 2);
  out.payload = udp.subspan(kUdpHeaderBytes, udp_length - kUdpHeaderBytes);
  return true;
}

}  // namespace gatsbi::vlp16
