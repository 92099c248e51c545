#pragma once
// Shared helpers for the VLP-16 tests: the shared captures and their reference decodes.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

namespace gatsbi::vlp16::test {

inline std::string lidarPath(std::string_view name) {
  return std::string(GATSBI_SHARED_DIR) + "/data/lidar/" + std::string(name);
}

inline std::vector<std::uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Reads a text file, decompressing *.gz with gzip(1), which every Debian system has.
inline std::string readText(const std::string& path) {
  std::string text;
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    const std::string command = "gzip -dc '" + path + "'";
    std::FILE* pipe = ::popen(command.c_str(), "r");
    if (pipe == nullptr) return text;
    char buffer[65536];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
    ::pclose(pipe);
    return text;
  }
  const std::vector<std::uint8_t> bytes = readFile(path);
  return std::string(bytes.begin(), bytes.end());
}

// One row of shared/data/lidar/expected/*.csv.
struct ReferenceRow {
  unsigned pkt = 0, block = 0, chan = 0, laser_id = 0;
  int vert_deg = 0;
  unsigned raw_dist = 0;
  double dist_m = 0;
  unsigned reflectivity = 0, az_block_cdeg = 0;
  double az_interp_cdeg = 0, t_offset_us = 0, t_toh_us = 0, x = 0, y = 0, z = 0;
};

inline constexpr std::string_view kReferenceHeader =
    "pkt,block,chan,laser_id,vert_deg,raw_dist,dist_m,reflectivity,az_block_cdeg,az_interp_cdeg,t_offset_us,"
    "t_toh_us,x,y,z";

// Returns false if the header or a row does not have the expected shape.
inline bool parseReference(const std::string& text, std::vector<ReferenceRow>& rows) {
  std::size_t at = text.find('\n');
  if (at == std::string::npos || std::string_view(text).substr(0, at) != kReferenceHeader) return false;
  ++at;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(at, end - at);
    at = end + 1;
    if (line.empty()) continue;
    double v[15];
    const char* p = line.c_str();
    for (int i = 0; i < 15; ++i) {
      char* next = nullptr;
      v[i] = std::strtod(p, &next);
      if (next == p || (i < 14 && *next != ',') || (i == 14 && *next != '\0')) return false;
      p = next + 1;
    }
    ReferenceRow r;
    r.pkt = static_cast<unsigned>(v[0]);
    r.block = static_cast<unsigned>(v[1]);
    r.chan = static_cast<unsigned>(v[2]);
    r.laser_id = static_cast<unsigned>(v[3]);
    r.vert_deg = static_cast<int>(v[4]);
    r.raw_dist = static_cast<unsigned>(v[5]);
    r.dist_m = v[6];
    r.reflectivity = static_cast<unsigned>(v[7]);
    r.az_block_cdeg = static_cast<unsigned>(v[8]);
    r.az_interp_cdeg = v[9];
    r.t_offset_us = v[10];
    r.t_toh_us = v[11];
    r.x = v[12];
    r.y = v[13];
    r.z = v[14];
    rows.push_back(r);
  }
  return true;
}

}  // namespace gatsbi::vlp16::test
