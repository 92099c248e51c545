#include <cstdio>
#include <cstring>

#include "tools/bench/bench.hpp"

namespace gatsbi::bench {

std::string Args::option(std::string_view name, std::string_view fallback) const {
  for (std::size_t i = 0; i + 1 < words.size(); ++i) {
    if (words[i] == name) return words[i + 1];
  }
  return std::string(fallback);
}

bool Args::flag(std::string_view name) const {
  for (const auto& w : words) {
    if (w == name) return true;
  }
  return false;
}

JsonLines::JsonLines(const std::string& path) : path_(path) {
  if (!path_.empty()) file_ = std::fopen(path_.c_str(), "w");
}
JsonLines::~JsonLines() {
  if (file_ != nullptr) std::fclose(file_);
}
void JsonLines::line(const std::string& json_object) {
  if (file_ != nullptr) {
    std::fprintf(file_, "%s\n", json_object.c_str());
    std::fflush(file_);
  }
}

}  // namespace gatsbi::bench

namespace {
struct Suite {
  const char* name;
  int (*run)(const gatsbi::bench::Args&);
  const char* usage;
};
constexpr Suite kSuites[] = {
    {"sched", gatsbi::bench::runSched, "sched [--seconds S] [--rate-hz R] [--spin-us U] [--rt-priority P] --json FILE"},
    {"gtsp", gatsbi::bench::runGtsp, "gtsp --dir DIR --budget-ms B [--max-nodes N] [--only NAME,...] [--tours OUTDIR] --json FILE"},
    {"map", gatsbi::bench::runMap, "map --json FILE"},
    {"rrt", gatsbi::bench::runRrt, "rrt [--budget-ms B] [--scenes LIST] [--problems N] [--seed S] [--reference] --json FILE"},
    {"lidar", gatsbi::bench::runLidar, "lidar --json FILE"},
    {"vision", gatsbi::bench::runVision, "vision --images DIR[,DIR] --masks DIR[,DIR] [--list FILE[,FILE]] --json FILE"},
};
}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2) {
    for (const Suite& s : kSuites) {
      if (std::strcmp(argv[1], s.name) == 0) {
        gatsbi::bench::Args args;
        for (int i = 2; i < argc; ++i) args.words.emplace_back(argv[i]);
        return s.run(args);
      }
    }
  }
  std::fprintf(stderr, "usage: gatsbi-bench SUITE [options] --json FILE\nsuites:\n");
  for (const Suite& s : kSuites) std::fprintf(stderr, "  %s\n", s.usage);
  return 2;
}
