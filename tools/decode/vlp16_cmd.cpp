// gatsbi-decode vlp16 FILE: every channel of every block of every VLP-16 data packet in a pcap or a
// raw payload dump, one CSV row each (the columns of shared/data/lidar/expected/), decoded by the
// flight decoder. No filtering and no de-duplication: zero distances and both dual returns appear.
#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/position.hpp"
#include "tools/decode/commands.hpp"

namespace gatsbi::tools {
namespace {
namespace v = gatsbi::vlp16;

constexpr const char* kHeader =
    "pkt,block,chan,laser_id,vert_deg,raw_dist,dist_m,reflectivity,az_block_cdeg,az_interp_cdeg,t_offset_us,"
    "t_toh_us,x,y,z\n";

int fail(const char* path, const char* what) {
  std::fprintf(stderr, "gatsbi-decode vlp16: %s: %s\n", path, what);
  return 2;
}

void printPacket(std::FILE* out, std::size_t index, const v::DataPacket& packet) {
  char row[256];
  for (unsigned b = 0; b < v::kBlocksPerPacket; ++b) {
    const v::DataBlock& block = packet.blocks[b];
    for (unsigned c = 0; c < v::kChannelsPerBlock; ++c) {
      const unsigned laser = v::laserId(c);
      const std::uint16_t raw = block.distance_2mm[c];
      const double distance_m = raw * v::kDistanceUnit_m;
      const double offset_us = v::firingOffset_us(packet.return_mode, b, c);
      const double azimuth_cdeg = v::interpolatedAzimuth_cdeg(packet, b, c);
      const v::SensorXyz xyz = v::sensorXyz(distance_m, laser, azimuth_cdeg);
      const int n = std::snprintf(row, sizeof row, "%zu,%u,%u,%u,%d,%u,%.3f,%u,%u,%.2f,%.3f,%.3f,%.4f,%.4f,%.4f\n",
                                  index, b, c, laser, v::kVerticalAngle_deg[laser], static_cast<unsigned>(raw),
                                  distance_m, static_cast<unsigned>(block.reflectivity[c]),
                                  static_cast<unsigned>(block.azimuth_cdeg), azimuth_cdeg, offset_us,
                                  packet.timestamp_us + offset_us, xyz.x_m, xyz.y_m, xyz.z_m);
      std::fwrite(row, 1, static_cast<std::size_t>(n), out);
    }
  }
}
}  // namespace

int decodeVlp16Main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: gatsbi-decode vlp16 FILE   (pcap or concatenated 1206-byte payloads)\n");
    return 2;
  }
  const char* path = argv[1];
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open file");
  const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fail(path, "read error");

  // First pass: the whole file must be readable, so a damaged file gives an error and no rows.
  char message[256];
  v::CaptureReader reader;
  v::CapturePayload payload;
  v::CaptureError status = reader.open(file);
  while (status == v::CaptureError::kNone) status = reader.next(payload);
  if (status != v::CaptureError::kEndOfCapture) {
    reader.describeError(message, sizeof message);
    return fail(path, message);
  }

  // Second pass: decode. Payloads are sorted by size, since the sensor's ports are configurable.
  reader.open(file);
  v::DataPacket packet;
  v::PositionDecoder positions;
  v::PositionPacket position;
  std::array<std::uint64_t, v::kPacketErrorCount> rejected{};
  std::size_t decoded = 0;
  std::size_t other = 0;
  while (reader.next(payload) == v::CaptureError::kNone) {
    if (payload.bytes.size() == v::kDataPacketBytes) {
      const v::PacketError error = v::parseDataPacket(payload.bytes, packet);
      if (error != v::PacketError::kNone) {
        ++rejected[static_cast<std::size_t>(error)];
        continue;
      }
      if (decoded == 0) std::fputs(kHeader, stdout);
      printPacket(stdout, decoded++, packet);
    } else if (payload.bytes.size() == v::kPositionPacketBytes) {
      positions.decode(payload.bytes, position);
    } else {
      ++other;
    }
  }
  if (std::fflush(stdout) != 0) return fail(path, "cannot write to stdout");

  std::uint64_t rejected_total = 0;
  std::string reasons;
  for (std::size_t i = 1; i < v::kPacketErrorCount; ++i) {
    rejected_total += rejected[i];
    if (rejected[i] == 0) continue;
    reasons += reasons.empty() ? " (" : ", ";
    reasons += v::toString(static_cast<v::PacketError>(i));
    reasons += '=' + std::to_string(rejected[i]);
  }
  if (!reasons.empty()) reasons += ')';
  const unsigned long long position_total = positions.counters().accepted + positions.counters().rejectedTotal();
  std::snprintf(message, sizeof message,
                "%llu data packets rejected%s, %llu position packets (%llu rejected), %zu other datagrams",
                static_cast<unsigned long long>(rejected_total), reasons.c_str(), position_total,
                static_cast<unsigned long long>(positions.counters().rejectedTotal()), other);
  if (decoded == 0) {
    std::string line = "no VLP-16 data packets decoded: ";
    line += message;
    return fail(path, line.c_str());
  }
  if (rejected_total != 0 || other != 0 || positions.counters().rejectedTotal() != 0) {
    std::fprintf(stderr, "gatsbi-decode vlp16: %s: note: %zu data packets decoded, %s\n", path, decoded, message);
  }
  return 0;
}

}  // namespace gatsbi::tools
