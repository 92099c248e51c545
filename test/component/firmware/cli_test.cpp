// The gatsbi program as a user meets it: --version, --check-config on good and bad files, and a
// short flight that leaves a readable flight log.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "core/log/reader.hpp"
#include "core/log/records.hpp"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int status = -1;
  std::string out;  // stdout and stderr together
};

Outcome run(const std::string& args) {
  Outcome r;
  const std::string cmd = std::string(GATSBI_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  return r;
}

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/gatsbi-cli-XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

int countLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(GatsbiCli, VersionNamesVersionBuildTargetAndLinkage) {
  const Outcome r = run("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("gatsbi "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nbuild: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\ntarget: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nlinkage: "), std::string::npos) << r.out;
}

TEST(GatsbiCli, SelfTestPassesTheGeometryStack) {
  const Outcome r = run("--self-test");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("ok"), std::string::npos);
}

TEST(GatsbiCli, ShippedConfigurationsAreValid) {
  for (const char* f : {"config/companion.toml", "config/sitl.toml"}) {
    const Outcome r = run(std::string("--check-config ") + GATSBI_SOURCE_DIR + "/" + f);
    EXPECT_EQ(r.status, 0) << f << ": " << r.out;
  }
}

TEST(GatsbiCli, MissingFileIsExitTwoNamingThePath) {
  const Outcome r = run("--check-config /nonexistent/gatsbi.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("/nonexistent/gatsbi.toml"), std::string::npos) << r.out;
  EXPECT_EQ(countLines(r.out), 1) << r.out;
}

TEST(GatsbiCli, EveryProblemIsOneLineNamingItsKey) {
  TempDir d;
  const std::string f = d.write("bad.toml",
                                "[view]\ncone_deg = \"wide\"\nfoo = 1\n[map]\nresolution_m = 5.0\n[exec]\nschedule_file = \"" +
                                    std::string(GATSBI_SOURCE_DIR) + "/config/schedule.toml\"\n");
  const Outcome r = run("--check-config " + f);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("view.cone_deg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("view.foo"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("map.resolution_m"), std::string::npos) << r.out;
  EXPECT_EQ(countLines(r.out), 3) << r.out;
  EXPECT_EQ(r.out.find("terminate"), std::string::npos);  // no exception escaped
}

TEST(GatsbiCli, ScheduleProblemsNameTheRow) {
  TempDir d;
  d.write("schedule.toml",
          "[[task]]\nname = \"log_flush\"\nrate_hz = 30\nbudget_us = 500\nkind = \"fixed\"\norder = 1\n"
          "[[task]]\nname = \"telemetry\"\nrate_hz = 1\nbudget_us = 500\nkind = \"fixed\"\norder = 2\n"
          "[[task]]\nname = \"warp_drive\"\nrate_hz = 1\nbudget_us = 500\nkind = \"fixed\"\norder = 3\n");
  const std::string f = d.write("c.toml", "[log]\nflush_rate_hz = 30\n");
  const Outcome r = run("--check-config " + f);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("warp_drive"), std::string::npos) << r.out;
}

TEST(GatsbiCli, GarbageIsRefusedNotCrashed) {
  TempDir d;
  std::string junk;
  for (int i = 0; i < 4096; ++i) junk.push_back(static_cast<char>((i * 7919) & 0xFF));
  const Outcome r = run("--check-config " + d.write("junk.toml", junk));
  EXPECT_EQ(r.status, 2) << r.out;
  const Outcome bad_arg = run("--bogus");
  EXPECT_EQ(bad_arg.status, 2);
  const Outcome no_value = run("--config");
  EXPECT_EQ(no_value.status, 2);
}

TEST(GatsbiCli, AShortFlightLeavesAReadableLog) {
  TempDir d;
  const std::string f = d.write("c.toml", "[exec]\nschedule_file = \"" + std::string(GATSBI_SOURCE_DIR) +
                                              "/config/schedule.toml\"\nmemory_budget_mib = 64\nmap_share_mib = 16\n"
                                              "[log]\ndir = \"" + d.path() + "/log\"\n");
  const Outcome r = run("--config " + f + " --duration-s 1.5");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("log_flush"), std::string::npos) << r.out;  // counters printed at the end
  // Every task of the schedule ran, the MAVLink and lidar ones included, although neither the
  // default serial device nor any sensor exists here: a missing device is retried, never fatal.
  for (const char* task : {"lidar_rx", "mavlink_link", "setpoint_stream", "mission", "telemetry"}) {
    EXPECT_NE(r.out.find(task), std::string::npos) << task << ": " << r.out;
  }
  EXPECT_NE(r.out.find("mavlink: state=waiting"), std::string::npos) << r.out;
  const fs::path log = fs::path(d.path()) / "log" / "flight-0001.log";
  ASSERT_TRUE(fs::exists(log)) << r.out;
  std::ifstream in(log, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_GT(bytes.size(), 100u);
  // The log's content is checked through the reader in gatsbi_log (see below).
  std::size_t config_records = 0, counter_records = 0, texts = 0;
  bool saw_shutdown = false;
  gatsbi::log::FlightLogReader reader({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  ASSERT_TRUE(reader.ok()) << "header";
  for (auto item = reader.next(); item.event != gatsbi::log::ReadEvent::kEnd; item = reader.next()) {
    if (item.event != gatsbi::log::ReadEvent::kRecord) continue;
    switch (static_cast<gatsbi::log::RecordType>(item.record.type)) {
      case gatsbi::log::RecordType::kConfig: ++config_records; break;
      case gatsbi::log::RecordType::kTaskCounters: ++counter_records; break;
      case gatsbi::log::RecordType::kText: {
        ++texts;
        auto t = gatsbi::log::decodePayload<gatsbi::log::TextRecord>(item.record.payload);
        if (t && t->message == "shutdown") saw_shutdown = true;
        break;
      }
      default: break;
    }
  }
  EXPECT_GE(config_records, 1u);
  EXPECT_GE(counter_records, 2u);
  EXPECT_GE(texts, 2u);
  EXPECT_TRUE(saw_shutdown);
  EXPECT_EQ(reader.stats().corrupt_regions, 0u);
  EXPECT_FALSE(reader.stats().tail_torn);
  // A second run gets a new file.
  ASSERT_EQ(run("--config " + f + " --duration-s 0.2").status, 0);
  EXPECT_TRUE(fs::exists(fs::path(d.path()) / "log" / "flight-0002.log"));
}

}  // namespace
