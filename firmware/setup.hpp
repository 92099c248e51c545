#pragma once
// Start-up: read and check the configuration and the schedule it names, the same way for
// `--check-config` and for flight, so that a configuration that checks clean is one that flies.
#include <optional>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/config/schedule.hpp"
#include "drivers/linux/file_storage.hpp"
#include "drivers/mavlink/signing.hpp"

namespace gatsbi::firmware {

struct SourcedProblem {
  std::string source;  // the file the problem is in
  config::Problem problem;
};

struct LoadedSetup {
  config::Params params;
  std::vector<config::TaskEntry> schedule;
  std::string config_text;
  std::string schedule_path;
  std::string detector_model_path;  // detector.model_file resolved beside the configuration
  // The MAVLink signing key, read and checked when mavlink.signing is on.
  std::optional<mavlink::SigningKey> signing_key;
  std::vector<SourcedProblem> problems;
  bool ok() const { return problems.empty(); }
  // One line per problem, each naming the file and the key.
  std::string report() const;
};

// Reads FILE, the schedule beside it, checks both and the wiring of the table against this build.
LoadedSetup loadSetup(const std::string& config_path);

struct LogPath {
  std::string path;
  std::string error;
};
// Creates log.dir and opens a new flight log file in it.
LogPath openFlightLog(const LoadedSetup& setup, linux_io::FileStorage& storage);

}  // namespace gatsbi::firmware
