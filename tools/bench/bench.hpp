#pragma once
// gatsbi-bench: one program, one suite per file. Each suite parses its own options, prints its
// figures to stdout and writes JSON lines to the --json file, the last line a summary with "suite".
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace gatsbi::bench {

struct Args {
  std::vector<std::string> words;  // everything after the suite name
  // Value of --name, or fallback. Marks nothing; unknown options are the suite's to reject.
  std::string option(std::string_view name, std::string_view fallback = "") const;
  bool flag(std::string_view name) const;
};

// Appends JSON lines to a file (or nowhere when the path is empty).
class JsonLines {
 public:
  explicit JsonLines(const std::string& path);
  ~JsonLines();
  JsonLines(const JsonLines&) = delete;
  JsonLines& operator=(const JsonLines&) = delete;
  bool ok() const { return path_.empty() || file_ != nullptr; }
  void line(const std::string& json_object);

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

int runSched(const Args& args);
int runGtsp(const Args& args);
int runMap(const Args& args);
int runRrt(const Args& args);
int runLidar(const Args& args);
int runVision(const Args& args);

}  // namespace gatsbi::bench
