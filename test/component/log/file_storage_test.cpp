// FileStorage over real files, /dev/full and a FIFO (to force partial and interrupted writes).
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "core/log/flight_log.hpp"
#include "drivers/linux/file_storage.hpp"

namespace gatsbi::linux_io {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "gatsbi-fs-XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

std::vector<std::uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::span<const std::uint8_t> bytesOf(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(FileStorage, CreatesAppendsAndFlushes) {
  TempDir d;
  const std::string path = d.file("a.log");
  FileStorage s;
  ASSERT_EQ(s.open(path.c_str()), exec::IoStatus::kOk);
  EXPECT_TRUE(s.isOpen());
  EXPECT_EQ(s.sizeBytes(), 0u);
  const exec::IoResult r = s.append(bytesOf("hello "));
  EXPECT_EQ(r.status, exec::IoStatus::kOk);
  EXPECT_EQ(r.bytes, 6u);
  EXPECT_EQ(s.append(bytesOf("world")).status, exec::IoStatus::kOk);
  EXPECT_EQ(s.append({}).status, exec::IoStatus::kOk);
  EXPECT_EQ(s.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(s.sizeBytes(), 11u);
  EXPECT_EQ(s.counters().appends, 3u);
  EXPECT_EQ(s.counters().bytes_appended, 11u);
  EXPECT_EQ(s.counters().flushes, 1u);
  EXPECT_EQ(s.counters().errors, 0u);
  const auto bytes = readFile(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "hello world");
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
}

TEST(FileStorage, ReopeningAppendsAtTheEnd) {
  TempDir d;
  const std::string path = d.file("b.log");
  {
    FileStorage s;
    ASSERT_EQ(s.open(path.c_str()), exec::IoStatus::kOk);
    s.append(bytesOf("abc"));
  }
  FileStorage s;
  ASSERT_EQ(s.open(path.c_str()), exec::IoStatus::kOk);
  EXPECT_EQ(s.sizeBytes(), 3u);
  s.append(bytesOf("def"));
  s.close();
  EXPECT_FALSE(s.isOpen());
  const auto bytes = readFile(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "abcdef");
}

TEST(FileStorage, ErrorsAreStatusesAndCounted) {
  TempDir d;
  FileStorage s;
  EXPECT_EQ(s.append(bytesOf("x")).status, exec::IoStatus::kClosed);
  EXPECT_EQ(s.flush(), exec::IoStatus::kClosed);
  EXPECT_EQ(s.open(d.file("no/such/dir/x.log").c_str()), exec::IoStatus::kError);
  EXPECT_EQ(s.counters().errors, 1u);
  EXPECT_EQ(s.counters().last_errno, ENOENT);
  EXPECT_FALSE(s.isOpen());
}

TEST(FileStorage, ADeviceWithNoSpaceReportsAnError) {
  FileStorage s;
  ASSERT_EQ(s.open("/dev/full"), exec::IoStatus::kOk);
  const exec::IoResult r = s.append(bytesOf("anything"));
  EXPECT_EQ(r.status, exec::IoStatus::kError);
  EXPECT_EQ(r.bytes, 0u);
  EXPECT_EQ(s.counters().last_errno, ENOSPC);
  EXPECT_EQ(s.counters().errors, 1u);
  EXPECT_EQ(s.counters().appends, 0u);
}

extern "C" void onTestSignal(int) {}

TEST(FileStorage, PartialAndInterruptedWritesAreCompleted) {
  // A FIFO with a slow reader that keeps interrupting the writer: write() returns early (partial)
  // or fails with EINTR, and append() must still deliver every byte, in order, exactly once.
  TempDir d;
  const std::string path = d.file("fifo");
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  struct sigaction sa {};
  sa.sa_handler = onTestSignal;  // no SA_RESTART: blocking writes are interrupted
  sigemptyset(&sa.sa_mask);
  struct sigaction old {};
  ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);

  std::vector<std::uint8_t> data(4 << 20);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 2654435761u >> 13);
  const pthread_t writer_thread = pthread_self();
  std::atomic<bool> done{false};
  std::vector<std::uint8_t> received;
  std::thread reader([&] {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    std::uint8_t chunk[8192];
    for (;;) {
      const ssize_t n = ::read(fd, chunk, sizeof chunk);
      if (n > 0) {
        received.insert(received.end(), chunk, chunk + n);
        if (!done.load()) pthread_kill(writer_thread, SIGUSR1);
      } else if (n == 0 || errno != EINTR) {
        break;
      }
    }
    ::close(fd);
  });
  FileStorage s;
  ASSERT_EQ(s.open(path.c_str()), exec::IoStatus::kOk);  // blocks until the reader opened
  const exec::IoResult r = s.append(data);
  done.store(true);
  s.close();
  reader.join();
  sigaction(SIGUSR1, &old, nullptr);
  EXPECT_EQ(r.status, exec::IoStatus::kOk);
  EXPECT_EQ(r.bytes, data.size());
  EXPECT_EQ(received.size(), data.size());
  EXPECT_TRUE(received == data);
  EXPECT_GT(s.counters().partial_writes + s.counters().eintr_retries, 0u) << "the signals did interrupt write()";
  EXPECT_EQ(s.counters().errors, 0u);
}

TEST(FileStorage, CarriesAFlightLogEndToEnd) {
  TempDir d;
  const std::string path = d.file("flight.log");
  FileStorage s;
  ASSERT_EQ(s.open(path.c_str()), exec::IoStatus::kOk);
  std::vector<std::uint8_t> buffer(8192);
  log::FlightLogWriter w(s, buffer, log::LogHeaderInfo{"e2e", 0, 0});
  for (int i = 0; i < 100; ++i) {
    w.writeText(i, log::Severity::kInfo, "line " + std::to_string(i));
    if (i % 10 == 9) {
      ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
    }
  }
  EXPECT_EQ(s.sizeBytes(), w.counters().bytes_flushed);
  const auto bytes = readFile(path);
  log::FlightLogReader r(bytes);
  ASSERT_TRUE(r.ok());
  int n = 0;
  for (auto item = r.next(); item.event == log::ReadEvent::kRecord; item = r.next()) {
    EXPECT_EQ(log::decodePayload<log::TextRecord>(item.record.payload)->message, "line " + std::to_string(n));
    ++n;
  }
  EXPECT_EQ(n, 100);
  EXPECT_EQ(r.stats().corrupt_regions, 0u);
  EXPECT_FALSE(r.stats().tail_torn);
}

}  // namespace
}  // namespace gatsbi::linux_io
