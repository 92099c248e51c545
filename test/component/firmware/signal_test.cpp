// gatsbi stops cleanly on SIGINT and SIGTERM: the log is flushed (the shutdown record is in it)
// and the task counters are printed.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "core/log/reader.hpp"
#include "core/log/records.hpp"

namespace {

namespace fs = std::filesystem;

bool logEndsWithShutdown(const fs::path& log) {
  std::ifstream in(log, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  gatsbi::log::FlightLogReader reader({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  if (!reader.ok()) return false;
  bool shutdown = false;
  for (auto item = reader.next(); item.event != gatsbi::log::ReadEvent::kEnd; item = reader.next()) {
    if (item.event != gatsbi::log::ReadEvent::kRecord ||
        item.record.type != static_cast<std::uint16_t>(gatsbi::log::RecordType::kText)) {
      continue;
    }
    auto t = gatsbi::log::decodePayload<gatsbi::log::TextRecord>(item.record.payload);
    if (t && t->message == "shutdown") shutdown = true;
  }
  return shutdown && reader.stats().corrupt_regions == 0 && !reader.stats().tail_torn;
}

class SignalStop : public ::testing::TestWithParam<int> {};

TEST_P(SignalStop, FlushesTheLogAndPrintsCounters) {
  char tmpl[] = "/tmp/gatsbi-sig-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string cfg = dir + "/c.toml", out = dir + "/out.txt";
  std::ofstream(cfg) << "[exec]\nschedule_file = \"" << GATSBI_SOURCE_DIR
                     << "/config/schedule.toml\"\nmemory_budget_mib = 64\nmap_share_mib = 16\n[log]\ndir = \"" << dir
                     << "/log\"\n";
  std::fflush(stdout);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    FILE* f = std::freopen(out.c_str(), "w", stdout);
    (void)f;
    execl(GATSBI_EXE, GATSBI_EXE, "--config", cfg.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until it is flying (the banner is printed after start-up), then signal it.
  for (int i = 0; i < 200; ++i) {
    std::ifstream in(out);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.find("flying with") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(kill(pid, GetParam()), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal instead of stopping";
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("log_flush"), std::string::npos) << text;
  EXPECT_NE(text.find("flushed"), std::string::npos) << text;
  EXPECT_TRUE(logEndsWithShutdown(fs::path(dir) / "log" / "flight-0001.log"));
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Signals, SignalStop, ::testing::Values(SIGINT, SIGTERM));

}  // namespace
