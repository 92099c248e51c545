#include "firmware/setup.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "drivers/linux/files.hpp"
#include "drivers/sim/stepped_clock.hpp"
#include "firmware/topology.hpp"

namespace gatsbi::firmware {
namespace {

// Swallows bytes: lets --check-config build the real topology without touching any file.
class DiscardStorage final : public exec::Storage {
 public:
  exec::IoResult append(std::span<const std::uint8_t> bytes) override { return {exec::IoStatus::kOk, bytes.size()}; }
  exec::IoStatus flush() override { return exec::IoStatus::kOk; }
};

void add(LoadedSetup& s, const std::string& source, std::vector<config::Problem> problems) {
  for (auto& p : problems) s.problems.push_back({source, std::move(p)});
}

constexpr std::size_t kMaxKeyFileBytes = 4096;

// mavlink.signing_key_file: relative to the configuration's folder; owner-only; 32 raw bytes or
// 64 hex digits. Problems name the key and the file.
void loadSigningKey(LoadedSetup& s, const std::string& config_path) {
  const char* key = "mavlink.signing_key_file";
  const std::string path = config::resolveBeside(config_path, s.params.mavlink.signing_key_file);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    s.problems.push_back({config_path, {key, "cannot read " + path + ": " + std::strerror(errno)}});
    return;
  }
  const mavlink::KeyFileModeError mode = mavlink::checkKeyFileMode(static_cast<std::uint32_t>(st.st_mode));
  if (mode != mavlink::KeyFileModeError::kOk) {
    s.problems.push_back({config_path, {key, path + ": " + mavlink::describe(mode)}});
    return;
  }
  linux_io::FileText text = linux_io::readTextFile(path, kMaxKeyFileBytes);
  if (!text.text) {
    s.problems.push_back({config_path, {key, text.error}});
    return;
  }
  mavlink::SigningKey k;
  const mavlink::KeyError e = mavlink::parseSigningKey(
      {reinterpret_cast<const std::uint8_t*>(text.text->data()), text.text->size()}, k);
  if (e != mavlink::KeyError::kOk) {
    s.problems.push_back({config_path, {key, path + ": " + mavlink::describe(e)}});
    return;
  }
  s.signing_key = k;
}

}  // namespace

std::string LoadedSetup::report() const {
  std::string out;
  for (const auto& p : problems) out += config::formatProblem(p.source, p.problem) + "\n";
  return out;
}

LoadedSetup loadSetup(const std::string& config_path) {
  LoadedSetup s;
  linux_io::FileText file = linux_io::readTextFile(config_path, config::kMaxConfigBytes);
  if (!file.text) {
    s.problems.push_back({config_path, {"", file.error}});
    return s;
  }
  s.config_text = std::move(*file.text);
  config::LoadResult loaded = config::loadConfig(s.config_text, config_path);
  add(s, config_path, std::move(loaded.problems));
  s.params = loaded.params;
  if (!s.ok()) return s;  // the schedule path itself may be what is wrong

  if (s.params.mavlink.signing) {
    loadSigningKey(s, config_path);
    if (!s.ok()) return s;
  }

  s.schedule_path = config::resolveBeside(config_path, s.params.exec.schedule_file);
  if (!s.params.detector.model_file.empty()) s.detector_model_path = config::resolveBeside(config_path, s.params.detector.model_file);
  linux_io::FileText sched = linux_io::readTextFile(s.schedule_path, config::kMaxConfigBytes);
  if (!sched.text) {
    s.problems.push_back({config_path, {"exec.schedule_file", sched.error}});
    return s;
  }
  config::ScheduleResult table = config::loadSchedule(*sched.text, s.schedule_path);
  add(s, s.schedule_path, std::move(table.problems));
  if (!s.ok()) return s;
  s.schedule = std::move(table.tasks);
  add(s, s.schedule_path, config::checkScheduleAgainstParams(s.params, s.schedule));
  if (!s.ok()) return s;

  // The table against this build's tasks and the scheduler's own checks (rates, frame fit).
  sim::SteppedClock clock;
  DiscardStorage discard;
  Topology probe(s.params, {clock, discard}, "check");
  add(s, s.schedule_path, probe.build(s.schedule));
  return s;
}

LogPath openFlightLog(const LoadedSetup& setup, linux_io::FileStorage& storage) {
  LogPath r;
  const std::string dir = config::resolveBeside(".", setup.params.log.dir);
  if (std::string e = linux_io::makeDirectories(dir); !e.empty()) {
    r.error = e + " (log.dir)";
    return r;
  }
  r.path = linux_io::nextFreePath(dir, "flight", ".log");
  if (r.path.empty()) {
    r.error = "no free flight log name in " + dir;
    return r;
  }
  if (storage.open(r.path.c_str()) != exec::IoStatus::kOk) r.error = "cannot open flight log " + r.path;
  return r;
}

}  // namespace gatsbi::firmware
