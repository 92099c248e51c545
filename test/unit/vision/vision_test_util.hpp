#pragma once
// Paths and small helpers shared by the vision tests (cwd is the repo root).
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace gatsbi::vision::testutil {

inline std::string modelPath() { return std::string(GATSBI_SOURCE_DIR) + "/models/crackdet-v1.gcm"; }
inline std::string dataDir() { return std::string(GATSBI_SHARED_DIR) + "/data/cracks"; }
inline std::string splitPath(const std::string& source) {
  return std::string(GATSBI_SOURCE_DIR) + "/tools/crackdet/splits/" + source + "_val.txt";
}

inline std::vector<std::uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

}  // namespace gatsbi::vision::testutil
