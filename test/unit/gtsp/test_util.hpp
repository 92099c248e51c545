#pragma once
// Helpers shared by the GTSP tests: reading files (tests may, core may not) and small builders.
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace gatsbi::gtsp::test {

inline std::string gtsplibDir() { return std::string(GATSBI_SHARED_DIR) + "/data/gtsplib"; }

inline std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct KnownRow {
  std::string name;
  int nodes = 0;
  int sets = 0;
  double best = 0.0;
  bool glns45 = false;
};

inline std::vector<KnownRow> readBestKnown() {
  std::vector<KnownRow> rows;
  std::istringstream in(readText(gtsplibDir() + "/best_known.tsv"));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string col;
    while (std::getline(ss, col, '\t')) cols.push_back(col);
    if (cols.size() < 8) continue;
    rows.push_back({cols[0], std::stoi(cols[1]), std::stoi(cols[2]), std::stod(cols[3]), cols[7].rfind("yes", 0) == 0});
  }
  return rows;
}

}  // namespace gatsbi::gtsp::test
