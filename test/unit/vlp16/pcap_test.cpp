// pcap reader and capture reader: byte orders, timestamp units, link types, skips, damage.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/pcap.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {
using Bytes = std::vector<std::uint8_t>;

void putBe16(Bytes& b, unsigned v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v));
}
void put32(Bytes& b, std::uint32_t v, bool big_endian) {
  for (int i = 0; i < 4; ++i) {
    const int shift = big_endian ? 24 - 8 * i : 8 * i;
    b.push_back(static_cast<std::uint8_t>(v >> shift));
  }
}
void put16(Bytes& b, unsigned v, bool big_endian) {
  if (big_endian) {
    putBe16(b, v);
  } else {
    b.push_back(static_cast<std::uint8_t>(v));
    b.push_back(static_cast<std::uint8_t>(v >> 8));
  }
}

struct IpOptions {
  std::uint8_t protocol = 17;
  std::uint16_t fragment = 0x4000;  // DF
  int udp_length_delta = 0;
  std::size_t ip_header_words = 5;
};

Bytes ipv4Udp(const Bytes& payload, std::uint16_t src_port, std::uint16_t dst_port, IpOptions o = {}) {
  Bytes b;
  const std::size_t header = o.ip_header_words * 4;
  b.push_back(static_cast<std::uint8_t>(0x40 | o.ip_header_words));
  b.push_back(0);
  putBe16(b, static_cast<unsigned>(header + 8 + payload.size()));
  putBe16(b, 0);
  putBe16(b, o.fragment);
  b.push_back(64);
  b.push_back(o.protocol);
  putBe16(b, 0);
  for (std::uint8_t v : {192, 168, 1, 201, 255, 255, 255, 255}) b.push_back(v);
  b.resize(header, 0);  // options, if any
  putBe16(b, src_port);
  putBe16(b, dst_port);
  putBe16(b, static_cast<unsigned>(8 + payload.size() + o.udp_length_delta));
  putBe16(b, 0);
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

Bytes ethernet(const Bytes& ip, unsigned ether_type = 0x0800, int vlan_tags = 0) {
  Bytes b(12, 0xAB);
  for (int i = 0; i < vlan_tags; ++i) {
    putBe16(b, i == 0 && vlan_tags == 2 ? 0x88A8 : 0x8100);
    putBe16(b, 42);
  }
  putBe16(b, ether_type);
  b.insert(b.end(), ip.begin(), ip.end());
  return b;
}

Bytes linuxSll(const Bytes& ip) {
  Bytes b;
  putBe16(b, 0);      // packet type
  putBe16(b, 1);      // ARPHRD_ETHER
  putBe16(b, 6);      // address length
  for (int i = 0; i < 8; ++i) b.push_back(0x11);
  putBe16(b, 0x0800);
  b.insert(b.end(), ip.begin(), ip.end());
  return b;
}

Bytes linuxSll2(const Bytes& ip) {
  Bytes b;
  putBe16(b, 0x0800);  // protocol
  putBe16(b, 0);       // reserved
  for (int i = 0; i < 4; ++i) b.push_back(0);  // interface index
  putBe16(b, 1);       // ARPHRD_ETHER
  b.push_back(0);      // packet type
  b.push_back(6);      // address length
  for (int i = 0; i < 8; ++i) b.push_back(0x22);
  b.insert(b.end(), ip.begin(), ip.end());
  return b;
}

struct PcapOptions {
  bool big_endian = false;
  bool nanosecond = false;
  std::uint32_t link_type = kLinkTypeEthernet;
};

Bytes pcapFile(const std::vector<Bytes>& frames, PcapOptions o = {}) {
  Bytes b;
  put32(b, o.nanosecond ? 0xA1B23C4D : 0xA1B2C3D4, o.big_endian);
  put16(b, 2, o.big_endian);
  put16(b, 4, o.big_endian);
  put32(b, 0, o.big_endian);
  put32(b, 0, o.big_endian);
  put32(b, 65535, o.big_endian);
  put32(b, o.link_type, o.big_endian);
  std::uint32_t t = 0;
  for (const Bytes& f : frames) {
    put32(b, 1'600'000'000u, o.big_endian);
    put32(b, 1000 + t++, o.big_endian);
    put32(b, static_cast<std::uint32_t>(f.size()), o.big_endian);
    put32(b, static_cast<std::uint32_t>(f.size()), o.big_endian);
    b.insert(b.end(), f.begin(), f.end());
  }
  return b;
}

std::vector<UdpDatagram> readAll(const Bytes& file, PcapReader& reader, PcapError& end) {
  std::vector<UdpDatagram> out;
  end = reader.open(file);
  UdpDatagram d;
  while (end == PcapError::kNone) {
    end = reader.next(d);
    if (end == PcapError::kNone) out.push_back(d);
  }
  return out;
}

Bytes payloadOf(std::size_t size, std::uint8_t fill) { return Bytes(size, fill); }

TEST(Vlp16Pcap, ReadsTheRealCaptureAndItsPorts) {
  const Bytes file = test::readFile(test::lidarPath("rust-lidar-utils_velodyne_example_2019.pcap"));
  PcapReader reader;
  PcapError end;
  const auto datagrams = readAll(file, reader, end);
  EXPECT_EQ(end, PcapError::kEndOfCapture);
  ASSERT_EQ(datagrams.size(), 84u);
  EXPECT_FALSE(reader.info().byte_swapped);
  EXPECT_FALSE(reader.info().nanosecond);
  EXPECT_EQ(reader.info().link_type, kLinkTypeEthernet);
  for (const UdpDatagram& d : datagrams) {
    EXPECT_EQ(d.payload.size(), kDataPacketBytes);
    EXPECT_EQ(d.dst_port, kDefaultDataPort);
    EXPECT_EQ(d.src_port, kDefaultDataPort);
    EXPECT_EQ(d.payload[0], 0xFF);
    EXPECT_EQ(d.payload[1], 0xEE);
  }
  EXPECT_EQ(reader.counters().records, 84u);
  EXPECT_EQ(reader.counters().skippedTotal(), 0u);
}

TEST(Vlp16Pcap, BothByteOrdersAndBothTimestampUnits) {
  const std::vector<Bytes> frames = {ethernet(ipv4Udp(payloadOf(1206, 1), 2368, 2368)),
                                     ethernet(ipv4Udp(payloadOf(512, 2), 8308, 8308))};
  for (bool big : {false, true}) {
    for (bool nano : {false, true}) {
      PcapReader reader;
      PcapError end;
      const auto d = readAll(pcapFile(frames, {big, nano}), reader, end);
      SCOPED_TRACE(std::string(big ? "big" : "little") + (nano ? " ns" : " us"));
      EXPECT_EQ(end, PcapError::kEndOfCapture);
      EXPECT_EQ(reader.info().byte_swapped, big);  // this test machine is little-endian
      EXPECT_EQ(reader.info().nanosecond, nano);
      EXPECT_EQ(reader.info().version_major, 2);
      EXPECT_EQ(reader.info().version_minor, 4);
      ASSERT_EQ(d.size(), 2u);
      EXPECT_EQ(d[0].payload.size(), 1206u);
      EXPECT_EQ(d[1].payload.size(), 512u);
      EXPECT_EQ(d[1].dst_port, 8308);
      EXPECT_EQ(d[1].record_index, 1u);
      EXPECT_EQ(d[0].capture_time_ns, 1'600'000'000LL * 1'000'000'000 + 1000 * (nano ? 1 : 1000));
      EXPECT_EQ(d[0].src_ip, 0xC0A801C9u);
    }
  }
}

TEST(Vlp16Pcap, LinkTypes) {
  const Bytes ip = ipv4Udp(payloadOf(100, 3), 1111, 2222);
  Bytes null_frame = {2, 0, 0, 0};
  null_frame.insert(null_frame.end(), ip.begin(), ip.end());
  const struct {
    std::uint32_t link;
    Bytes frame;
  } cases[] = {{kLinkTypeEthernet, ethernet(ip)},         {kLinkTypeEthernet, ethernet(ip, 0x0800, 1)},
               {kLinkTypeEthernet, ethernet(ip, 0x0800, 2)}, {kLinkTypeLinuxSll, linuxSll(ip)},
               {kLinkTypeLinuxSll2, linuxSll2(ip)},        {kLinkTypeRaw, ip},
               {kLinkTypeIpv4, ip},                        {kLinkTypeNull, null_frame}};
  for (const auto& c : cases) {
    PcapReader reader;
    PcapError end;
    const auto d = readAll(pcapFile({c.frame}, {.link_type = c.link}), reader, end);
    SCOPED_TRACE("link type " + std::to_string(c.link));
    EXPECT_EQ(end, PcapError::kEndOfCapture);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].src_port, 1111);
    EXPECT_EQ(d[0].dst_port, 2222);
    EXPECT_EQ(d[0].payload.size(), 100u);
    EXPECT_EQ(d[0].payload[0], 3);
  }
  PcapReader reader;
  EXPECT_EQ(reader.open(pcapFile({}, {.link_type = 105})), PcapError::kUnsupportedLinkType);  // 802.11
}

TEST(Vlp16Pcap, SkipsWhatIsNotUdpOverIpv4AndCountsWhy) {
  const Bytes payload = payloadOf(64, 9);
  Bytes bad_ihl = ipv4Udp(payload, 1, 2);
  bad_ihl[0] = 0x43;
  Bytes long_total = ipv4Udp(payload, 1, 2);
  long_total[2] = 0x7F;
  const std::vector<Bytes> frames = {
      ethernet(ipv4Udp(payload, 1, 2)),                         // kept
      ethernet(Bytes(28, 0), 0x0806),                           // ARP
      ethernet(Bytes(40, 0x60), 0x86DD),                        // IPv6
      ethernet(ipv4Udp(payload, 1, 2, {.protocol = 6})),        // TCP
      ethernet(ipv4Udp(payload, 1, 2, {.fragment = 0x2000})),   // more fragments
      ethernet(ipv4Udp(payload, 1, 2, {.fragment = 0x0010})),   // later fragment
      ethernet(ipv4Udp(payload, 1, 2, {.udp_length_delta = 1})),  // UDP longer than IP
      ethernet(ipv4Udp(payload, 1, 2, {.udp_length_delta = -70})),  // UDP shorter than its header
      ethernet(bad_ihl),
      ethernet(long_total),
      Bytes(10, 0),                                             // shorter than Ethernet
      ethernet(ipv4Udp(payload, 3, 4, {.ip_header_words = 6})),  // kept: IP options
  };
  PcapReader reader;
  PcapError end;
  const auto d = readAll(pcapFile(frames), reader, end);
  EXPECT_EQ(end, PcapError::kEndOfCapture);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[1].src_port, 3);
  EXPECT_EQ(d[1].payload.size(), 64u);
  const auto& s = reader.counters().skipped;
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kNotIpv4)], 2u);
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kNotUdp)], 1u);
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kIpv4Fragment)], 2u);
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kBadUdpHeader)], 2u);
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kBadIpv4Header)], 2u);
  EXPECT_EQ(s[static_cast<std::size_t>(FrameSkip::kShortLinkHeader)], 1u);
  EXPECT_EQ(reader.counters().records, frames.size());
}

TEST(Vlp16Pcap, EthernetTrailerAfterTheIpPacketIsIgnored) {
  Bytes frame = ethernet(ipv4Udp(payloadOf(20, 5), 7, 8));
  frame.insert(frame.end(), {0xDE, 0xAD, 0xBE, 0xEF});  // FCS
  PcapReader reader;
  PcapError end;
  const auto d = readAll(pcapFile({frame}), reader, end);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].payload.size(), 20u);
}

TEST(Vlp16Pcap, DamagedFilesGiveErrorsNotCrashes) {
  const Bytes real = test::readFile(test::lidarPath("rust-lidar-utils_velodyne_example_2019.pcap"));
  PcapReader reader;
  EXPECT_EQ(reader.open(Bytes{}), PcapError::kFileTooShort);
  EXPECT_EQ(reader.open(Bytes(real.begin(), real.begin() + 23)), PcapError::kFileTooShort);
  Bytes bad_magic = real;
  bad_magic[0] ^= 0xFF;
  EXPECT_EQ(reader.open(bad_magic), PcapError::kBadMagic);
  Bytes bad_version = real;
  bad_version[4] = 3;
  EXPECT_EQ(reader.open(bad_version), PcapError::kUnsupportedVersion);
  const Bytes pcapng = {0x0A, 0x0D, 0x0D, 0x0A, 0x1C, 0, 0, 0, 0x4D, 0x3C, 0x2B, 0x1A};
  EXPECT_EQ(reader.open(pcapng), PcapError::kPcapNgUnsupported);
  UdpDatagram d;
  EXPECT_EQ(reader.next(d), PcapError::kPcapNgUnsupported);  // sticky

  // Cut inside the second record header, then inside the second record's data.
  const std::size_t record = 16 + 1248;
  PcapError end;
  auto got = readAll(Bytes(real.begin(), real.begin() + 24 + record + 10), reader, end);
  EXPECT_EQ(end, PcapError::kTruncatedRecordHeader);
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(reader.offset(), 24 + record);
  got = readAll(Bytes(real.begin(), real.begin() + 24 + record + 100), reader, end);
  EXPECT_EQ(end, PcapError::kTruncatedRecordData);
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(reader.next(d), PcapError::kTruncatedRecordData);  // sticky

  Bytes huge = real;
  huge[24 + 8] = huge[24 + 9] = huge[24 + 10] = huge[24 + 11] = 0xFF;
  got = readAll(huge, reader, end);
  EXPECT_EQ(end, PcapError::kRecordTooLong);
  EXPECT_TRUE(got.empty());

  PcapReader unopened;
  EXPECT_EQ(unopened.next(d), PcapError::kNotOpen);
}

TEST(Vlp16Capture, RawPayloadDumpsAndFormatDetection) {
  const Bytes raw = test::readFile(test::lidarPath("einride_vlp16-go_recording.bin"));
  CaptureReader reader;
  ASSERT_EQ(reader.open(raw), CaptureError::kNone);
  EXPECT_EQ(reader.format(), CaptureFormat::kRawPayloads);
  CapturePayload p;
  std::size_t n = 0;
  while (reader.next(p) == CaptureError::kNone) {
    EXPECT_EQ(p.bytes.size(), kDataPacketBytes);
    EXPECT_EQ(p.bytes.data(), raw.data() + n * kDataPacketBytes);
    EXPECT_EQ(p.index, n);
    ++n;
  }
  EXPECT_EQ(n, 1000u);

  EXPECT_EQ(reader.open(Bytes(raw.begin(), raw.begin() + 1207)), CaptureError::kNotACapture);
  char message[200];
  reader.describeError(message, sizeof message);
  EXPECT_NE(std::string(message).find("1207"), std::string::npos) << message;
  EXPECT_EQ(reader.next(p), CaptureError::kNotACapture);
  EXPECT_EQ(reader.open(Bytes{}), CaptureError::kEmpty);

  const Bytes pcap = test::readFile(test::lidarPath("nebula_vlp16_1673400471837873222.pcap"));
  ASSERT_EQ(reader.open(pcap), CaptureError::kNone);
  EXPECT_EQ(reader.format(), CaptureFormat::kPcap);
  ASSERT_EQ(reader.open(Bytes(pcap.begin(), pcap.end() - 1)), CaptureError::kNone);
  n = 0;
  CaptureError status;
  while ((status = reader.next(p)) == CaptureError::kNone) ++n;
  EXPECT_EQ(status, CaptureError::kPcap);
  EXPECT_EQ(reader.pcapError(), PcapError::kTruncatedRecordData);
  EXPECT_EQ(n, 602u);
  reader.describeError(message, sizeof message);
  EXPECT_NE(std::string(message).find("truncated"), std::string::npos) << message;
}

}  // namespace
}  // namespace gatsbi::vlp16
