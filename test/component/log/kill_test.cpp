// The kill test: a child process writes a flight log through FileStorage and FlightLogWriter and
// is SIGKILLed at a random moment; the parent then reads the file. Everything the child reported
// as flushed must read back intact, in order, without gaps, and nothing else may be misread.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/log/codec.hpp"
#include "core/log/flight_log.hpp"
#include "drivers/linux/file_storage.hpp"

namespace gatsbi::log {
namespace {

constexpr int kIterations = 200;
constexpr std::uint64_t kSeed = 0x6A7D5B1E;
constexpr int kMaxDelayUs = 20000;
constexpr std::uint64_t kMaxRecords = 100000;  // bounds the file if the child outruns the kill
constexpr std::uint32_t kTag = 0x4B494C4Cu;    // "KILL"
constexpr std::size_t kMaxFiller = 96;

// The payload of record seq: seq, then a filler whose length and bytes follow from seq.
std::size_t makeData(std::uint64_t seq, std::uint8_t* out) {
  storeLe<std::uint64_t>(out, seq);
  const std::size_t filler = (seq * 13) % kMaxFiller;
  for (std::size_t i = 0; i < filler; ++i) out[8 + i] = static_cast<std::uint8_t>(seq * 31 + i * 7);
  return 8 + filler;
}

exec::TimeUs timestampOf(std::uint64_t seq) { return static_cast<exec::TimeUs>(seq * 100 + 5); }

bool writeWord(int fd, std::uint64_t value) {
  std::uint8_t word[8];
  storeLe<std::uint64_t>(word, value);
  // 8 bytes is below PIPE_BUF: the parent never sees half a word.
  ssize_t w;
  do {
    w = ::write(fd, word, sizeof word);
  } while (w < 0 && errno == EINTR);
  return w == static_cast<ssize_t>(sizeof word);
}

// Sent once before the log is opened, so that the parent's random delay starts when the child
// runs, not when fork() returns (which on a loaded machine can be much later).
constexpr std::uint64_t kStartedWord = ~std::uint64_t{0};

[[noreturn]] void childMain(const std::string& path, int ack_fd, int flush_every, std::uint32_t session) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (!writeWord(ack_fd, kStartedWord)) _exit(9);
  linux_io::FileStorage storage;
  if (storage.open(path.c_str()) != exec::IoStatus::kOk) _exit(10);
  std::vector<std::uint8_t> buffer(64 * 1024);
  FlightLogWriter writer(storage, buffer, LogHeaderInfo{"kill-test", 0, session});
  std::uint8_t data[8 + kMaxFiller];
  for (std::uint64_t seq = 0; seq < kMaxRecords; ++seq) {
    const std::size_t n = makeData(seq, data);
    if (!writer.write(timestampOf(seq), BinaryRecord{kTag, Bytes(data, n)})) _exit(11);
    if ((seq + 1) % static_cast<std::uint64_t>(flush_every) == 0) {
      if (writer.flush() != exec::IoStatus::kOk) _exit(12);
      if (!writeWord(ack_fd, seq)) _exit(13);
    }
  }
  for (;;) pause();
}

struct Outcome {
  std::optional<std::uint64_t> last_ack;
  std::uint64_t records_read = 0;
  bool torn = false;
  bool header_ok = false;
  std::size_t acked_end = 0;  // where the last acknowledged record ends in the file
};

std::vector<std::uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Checks the bytes of one killed child's file against its acknowledgements; returns what it saw.
Outcome checkBytes(const std::vector<std::uint8_t>& bytes, std::optional<std::uint64_t> last_ack, int iteration) {
  Outcome o;
  o.last_ack = last_ack;
  FlightLogReader reader(bytes);
  if (!reader.ok()) {
    // Killed before (or during) the first append: acceptable only if nothing was acknowledged.
    EXPECT_FALSE(last_ack.has_value()) << "iteration " << iteration << ": " << describe(reader.header().status);
    EXPECT_TRUE(reader.header().status == HeaderStatus::kEmpty || reader.header().status == HeaderStatus::kTruncated)
        << "iteration " << iteration << ": " << describe(reader.header().status);
    return o;
  }
  o.header_ok = true;
  EXPECT_EQ(reader.header().header.build_id, "kill-test");
  EXPECT_EQ(reader.header().header.session_id, static_cast<std::uint32_t>(iteration));
  std::uint64_t expected = 0;
  std::uint8_t want[8 + kMaxFiller];
  for (ReadItem item = reader.next(); item.event != ReadEvent::kEnd; item = reader.next()) {
    if (item.event == ReadEvent::kTornTail) {
      o.torn = true;
      EXPECT_EQ(item.offset + item.bytes, bytes.size()) << "iteration " << iteration << ": a tear only at the end";
      continue;
    }
    if (o.torn) {
      ADD_FAILURE() << "iteration " << iteration << ": item after the torn tail";
      break;
    }
    if (item.event != ReadEvent::kRecord) {
      ADD_FAILURE() << "iteration " << iteration << ": unexpected event " << static_cast<int>(item.event)
                    << " at offset " << item.offset << " (" << describe(item.reason) << ")";
      break;
    }
    const auto rec = decodePayload<BinaryRecord>(item.record.payload);
    if (!rec || item.record.type != static_cast<std::uint16_t>(RecordType::kBinary) || rec->tag != kTag ||
        rec->data.size() < 8) {
      ADD_FAILURE() << "iteration " << iteration << ": a record that was never written at offset " << item.offset;
      break;
    }
    const std::uint64_t seq = loadLe<std::uint64_t>(rec->data.data());
    if (seq != expected) {
      ADD_FAILURE() << "iteration " << iteration << ": seq " << seq << " where " << expected << " was due";
      break;
    }
    const std::size_t n = makeData(seq, want);
    const bool same = rec->data.size() == n && std::equal(rec->data.begin(), rec->data.end(), want) &&
                      item.record.timestamp_us == timestampOf(seq);
    if (!same) {
      ADD_FAILURE() << "iteration " << iteration << ": record " << seq << " does not match what was written";
      break;
    }
    if (last_ack && seq == *last_ack) o.acked_end = item.offset + item.bytes;
    ++expected;
  }
  o.records_read = expected;
  if (last_ack) {
    EXPECT_GT(expected, *last_ack) << "iteration " << iteration << ": acknowledged seq " << *last_ack
                                   << " but only " << expected << " records read";
  }
  return o;
}

// The cut must keep the header, which the first acknowledged flush made durable.
std::size_t headerEnd(const std::vector<std::uint8_t>& bytes) {
  const HeaderParse h = parseHeader(bytes);
  return h.status == HeaderStatus::kOk ? h.header.header_bytes : bytes.size();
}

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "gatsbi-kill-XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty() && !keep_) std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  void keep() { keep_ = true; }

 private:
  std::string path_;
  bool keep_ = false;
};

TEST(LogKill, FlushedRecordsSurviveSigkillAtRandomMoments) {
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  std::mt19937_64 rng(kSeed);
  int with_ack = 0;
  int torn = 0;
  int no_header = 0;
  int cut_torn = 0;
  std::uint64_t total_read = 0;
  std::uint64_t max_read = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int it = 0; it < kIterations; ++it) {
    const int flush_every = 1 + static_cast<int>(rng() % 32);
    const int delay_us = static_cast<int>(rng() % (kMaxDelayUs + 1));
    const std::string path = dir.path() + "/kill_" + std::to_string(it) + ".log";
    int fds[2];
    ASSERT_EQ(pipe2(fds, O_CLOEXEC), 0);
    std::fflush(nullptr);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      childMain(path, fds[1], flush_every, static_cast<std::uint32_t>(it));
    }
    ::close(fds[1]);
    std::uint8_t started[8];
    std::size_t got = 0;
    while (got < sizeof started) {
      const ssize_t n = ::read(fds[0], started + got, sizeof started - got);
      if (n > 0) {
        got += static_cast<std::size_t>(n);
      } else if (n == 0 || errno != EINTR) {
        break;
      }
    }
    if (got != sizeof started || loadLe<std::uint64_t>(started) != kStartedWord) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      FAIL() << "iteration " << it << ": the child did not start";
    }
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "iteration " << it << ": child ended on its own, exit code " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);

    // The child is dead and the parent's write end is closed: read acknowledgements to EOF.
    std::vector<std::uint8_t> acks;
    std::uint8_t chunk[4096];
    for (;;) {
      const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
      if (n > 0) {
        acks.insert(acks.end(), chunk, chunk + n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        break;
      }
    }
    ::close(fds[0]);
    ASSERT_EQ(acks.size() % 8, 0u);
    std::optional<std::uint64_t> last_ack;
    for (std::size_t i = 0; i < acks.size(); i += 8) {
      const std::uint64_t a = loadLe<std::uint64_t>(acks.data() + i);
      if (last_ack) {
        EXPECT_GT(a, *last_ack);
      }
      last_ack = a;
    }

    const std::vector<std::uint8_t> bytes = readFile(path);
    const Outcome o = checkBytes(bytes, last_ack, it);
    // A power cut, unlike SIGKILL, may also lose what the page cache held after the last
    // fdatasync: cut the file anywhere after the last acknowledged record and check again.
    if (!::testing::Test::HasFailure() && o.header_ok && bytes.size() > o.acked_end) {
      const std::size_t from = std::max(o.acked_end, headerEnd(bytes));
      const std::size_t cut = from + static_cast<std::size_t>(rng() % (bytes.size() - from + 1));
      const std::vector<std::uint8_t> cut_bytes(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
      const Outcome c = checkBytes(cut_bytes, last_ack, it);
      cut_torn += c.torn ? 1 : 0;
    }
    if (::testing::Test::HasFailure()) {
      std::printf("kill test failed at iteration %d (seed %llu, flush every %d, delay %d us); file kept at %s\n", it,
                  static_cast<unsigned long long>(kSeed), flush_every, delay_us, path.c_str());
      dir.keep();
      return;
    }
    with_ack += o.last_ack ? 1 : 0;
    torn += o.torn ? 1 : 0;
    no_header += o.header_ok ? 0 : 1;
    total_read += o.records_read;
    max_read = std::max(max_read, o.records_read);
    std::filesystem::remove(path);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("kill test: %d iterations in %.1f s, %d with acknowledged flushes, %d torn tails, %d without a header, "
              "%llu records read (max %llu in one file); %d of the files cut after the last acknowledged "
              "record ended torn\n",
              kIterations, s, with_ack, torn, no_header, static_cast<unsigned long long>(total_read),
              static_cast<unsigned long long>(max_read), cut_torn);
  // The random delays must exercise kills after flushes, not only before the first one (the
  // threshold is low because a slow disk makes the first fdatasync take a good part of 20 ms).
  EXPECT_GE(with_ack, kIterations / 10);
}

}  // namespace
}  // namespace gatsbi::log
