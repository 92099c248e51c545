// libFuzzer harness: pcap / raw capture reader, with every payload handed to the packet decoders.
#include <array>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/pcap.hpp"
#include "drivers/vlp16/position.hpp"

namespace {
namespace v = gatsbi::vlp16;

void check(bool ok) {
  if (!ok) std::abort();
}

bool inside(std::span<const std::uint8_t> part, const std::uint8_t* begin, std::size_t size) {
  return part.empty() || (part.data() >= begin && part.data() + part.size() <= begin + size);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> input(data, size);

  v::PcapReader pcap;
  v::UdpDatagram datagram;
  v::PcapError status = pcap.open(input);
  std::size_t datagrams = 0;
  while (status == v::PcapError::kNone) {
    status = pcap.next(datagram);
    if (status != v::PcapError::kNone) break;
    check(inside(datagram.payload, data, size));
    check(pcap.offset() <= size);
    ++datagrams;
  }
  check(pcap.next(datagram) == status || status == v::PcapError::kNone);  // errors are sticky
  check(pcap.counters().udp_datagrams == datagrams);
  check(pcap.counters().records >= datagrams);

  v::CaptureReader capture;
  v::CapturePayload payload;
  v::PacketDecoder packets;
  v::PositionDecoder positions;
  v::PositionPacket position;
  std::array<v::Point, v::kPointsPerPacket> points;
  v::CaptureError cs = capture.open(input);
  while (cs == v::CaptureError::kNone) {
    cs = capture.next(payload);
    if (cs != v::CaptureError::kNone) break;
    check(inside(payload.bytes, data, size));
    if (payload.bytes.size() == v::kDataPacketBytes) {
      check(packets.decode(payload.bytes, points).point_count <= v::kPointsPerPacket);
    } else if (payload.bytes.size() == v::kPositionPacketBytes) {
      positions.decode(payload.bytes, position);
    }
  }
  char message[256];
  capture.describeError(message, sizeof message);
  return 0;
}
