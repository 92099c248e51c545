// SerialPort on a pty pair: the test holds the master (the "autopilot"), the port opens the slave
// by path. Raw mode read back with tcgetattr, partial reads, non-blocking writes into a peer that
// does not read, hang-up when the master closes, and replug through a symlink re-pointed at a new
// pty slave.
#include "drivers/linux/serial_port.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace gatsbi::linux_io {
namespace {

using exec::IoStatus;
constexpr int kGenerousTimeoutMs = 2000;

// A pty whose slave is reachable by path; the slave descriptor openpty() returns is closed so
// that the port under test is the slave's only user.
struct Pty {
  int master = -1;
  std::string slave_path;
  bool open() {
    int slave = -1;
    char name[128] = {};
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return false;
    slave_path = name;
    // Keep the master non-blocking so a test never hangs on it.
    termios t{};
    ::tcgetattr(slave, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave, TCSANOW, &t);
    ::close(slave);
    return true;
  }
  void closeMaster() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  ~Pty() { closeMaster(); }
};

bool waitReadable(int fd, int timeout_ms = kGenerousTimeoutMs) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

SerialConfig portConfig(const std::string& path, std::uint32_t baud = 921600) {
  SerialConfig c;
  c.device = path;
  c.baud = baud;
  return c;
}

// Writes all of `bytes` to the master, waiting (generously) while the pty is full.
bool masterWriteAll(int master, const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(master, bytes.data() + done, bytes.size() - done);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// Reads from the port until `want` bytes arrived, polling with a timeout between tries.
std::vector<std::uint8_t> portReadExactly(SerialPort& port, std::size_t want, std::size_t chunk) {
  std::vector<std::uint8_t> got;
  std::vector<std::uint8_t> buffer(chunk);
  for (int tries = 0; got.size() < want && tries < 1000; ++tries) {
    const exec::IoResult r = port.read(buffer);
    if (r.status == IoStatus::kOk) {
      EXPECT_LE(r.bytes, chunk);
      got.insert(got.end(), buffer.begin(), buffer.begin() + r.bytes);
    } else if (r.status == IoStatus::kWouldBlock) {
      waitReadable(port.fd(), 50);
    } else {
      break;
    }
  }
  return got;
}

TEST(SerialPort, BaudTable) {
  EXPECT_EQ(baudConstant(9600), static_cast<unsigned>(B9600));
  EXPECT_EQ(baudConstant(115200), static_cast<unsigned>(B115200));
  EXPECT_EQ(baudConstant(921600), static_cast<unsigned>(B921600));
  EXPECT_EQ(baudConstant(3000000), static_cast<unsigned>(B3000000));
  EXPECT_EQ(baudConstant(12345), 0u);
  EXPECT_EQ(baudConstant(0), 0u);
}

TEST(SerialPort, RefusesBadConfigurationAsValues) {
  SerialPort port;
  EXPECT_EQ(port.open(portConfig("")).error, SerialOpenError::kBadPath);
  EXPECT_EQ(port.open(portConfig(std::string(400, 'x'))).error, SerialOpenError::kBadPath);
  Pty pty;
  ASSERT_TRUE(pty.open());
  EXPECT_EQ(port.open(portConfig(pty.slave_path, 12345)).error, SerialOpenError::kBadBaud);
  const SerialOpenResult missing = port.open(portConfig("/nonexistent/ttyGATSBI"));
  EXPECT_EQ(missing.error, SerialOpenError::kOpen);
  EXPECT_EQ(missing.os_errno, ENOENT);
  EXPECT_EQ(port.open(portConfig("/dev/null")).error, SerialOpenError::kNotATty);
  EXPECT_FALSE(port.isOpen());
  std::array<std::uint8_t, 4> b{};
  EXPECT_EQ(port.read(b).status, IoStatus::kClosed);
  EXPECT_EQ(port.write(b).status, IoStatus::kClosed);
}

TEST(SerialPort, OpensInRawModeNonBlocking) {
  Pty pty;
  ASSERT_TRUE(pty.open());
  // Start from cooked settings so the test sees the port change them.
  {
    const int fd = ::open(pty.slave_path.c_str(), O_RDWR | O_NOCTTY);
    ASSERT_GE(fd, 0);
    termios t{};
    ASSERT_EQ(::tcgetattr(fd, &t), 0);
    t.c_lflag |= ICANON | ECHO | ISIG | IEXTEN;
    t.c_iflag |= ICRNL | IXON;
    t.c_oflag |= OPOST;
    t.c_cflag |= PARENB;
    ASSERT_EQ(::tcsetattr(fd, TCSANOW, &t), 0);
    ::close(fd);
  }
  SerialPort port;
  const SerialOpenResult r = port.open(portConfig(pty.slave_path, 921600));
  ASSERT_TRUE(r.ok()) << toString(r.error) << " errno " << r.os_errno;
  ASSERT_TRUE(port.isOpen());

  termios t{};
  ASSERT_EQ(::tcgetattr(port.fd(), &t), 0);
  EXPECT_EQ(t.c_lflag & (ICANON | ECHO | ECHONL | ISIG | IEXTEN), 0u);
  EXPECT_EQ(t.c_iflag & (IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF), 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_NE(t.c_cflag & CLOCAL, 0u);
  EXPECT_NE(t.c_cflag & CREAD, 0u);
  EXPECT_EQ(t.c_cc[VMIN], 0);
  EXPECT_EQ(t.c_cc[VTIME], 0);
  EXPECT_EQ(::cfgetospeed(&t), static_cast<speed_t>(B921600));
  EXPECT_EQ(::cfgetispeed(&t), static_cast<speed_t>(B921600));
  const int flags = ::fcntl(port.fd(), F_GETFL);
  EXPECT_NE(flags & O_NONBLOCK, 0);
  EXPECT_NE(::fcntl(port.fd(), F_GETFD) & FD_CLOEXEC, 0);

  std::array<std::uint8_t, 16> b{};
  const exec::IoResult idle = port.read(b);
  EXPECT_EQ(idle.status, IoStatus::kWouldBlock);
  EXPECT_EQ(port.counters().read_would_block, 1u);
}

TEST(SerialPort, PartialReadsDeliverEveryByteInOrder) {
  Pty pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(portConfig(pty.slave_path)).ok());
  std::vector<std::uint8_t> sent(1000);
  for (std::size_t i = 0; i < sent.size(); ++i) sent[i] = static_cast<std::uint8_t>(i * 7 + 3);
  sent[10] = '\r';  // raw mode: no CR/NL translation
  sent[11] = '\n';
  sent[12] = 0x03;  // no ^C signal
  sent[13] = 0x11;  // no XON/XOFF
  ASSERT_TRUE(masterWriteAll(pty.master, sent));
  const std::vector<std::uint8_t> got = portReadExactly(port, sent.size(), 37);
  EXPECT_EQ(got, sent);
  EXPECT_EQ(port.counters().bytes_in, sent.size());
  EXPECT_GT(port.counters().reads, sent.size() / 37);
  std::array<std::uint8_t, 8> b{};
  EXPECT_EQ(port.read(b).status, IoStatus::kWouldBlock);
}

TEST(SerialPort, WritesNeverBlockWhenThePeerDoesNotRead) {
  Pty pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(portConfig(pty.slave_path)).ok());
  std::vector<std::uint8_t> chunk(4096, 0x55);
  std::size_t written = 0;
  bool would_block = false;
  for (int i = 0; i < 10000 && !would_block; ++i) {
    const exec::IoResult r = port.write(chunk);
    if (r.status == IoStatus::kWouldBlock) {
      EXPECT_EQ(r.bytes, 0u);
      would_block = true;
    } else {
      ASSERT_EQ(r.status, IoStatus::kOk);
      EXPECT_LE(r.bytes, chunk.size());
      written += r.bytes;
    }
  }
  EXPECT_TRUE(would_block) << "the pty never filled after " << written << " bytes";
  EXPECT_GT(written, 0u);
  EXPECT_EQ(port.counters().bytes_out, written);
  EXPECT_GE(port.counters().write_would_block, 1u);

  // Once the peer reads, the port takes bytes again; everything written arrives.
  std::vector<std::uint8_t> buffer(65536);
  std::size_t drained = 0;
  while (drained < written && waitReadable(pty.master, 200)) {
    const ssize_t n = ::read(pty.master, buffer.data(), buffer.size());
    if (n <= 0) break;
    drained += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(drained, written);
  EXPECT_EQ(port.write(chunk).status, IoStatus::kOk);
}

TEST(SerialPort, MasterClosedIsAHangUp) {
  Pty pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(portConfig(pty.slave_path)).ok());
  pty.closeMaster();
  std::array<std::uint8_t, 64> b{};
  exec::IoResult r = port.read(b);
  EXPECT_EQ(r.status, IoStatus::kClosed);
  EXPECT_FALSE(port.isOpen());
  EXPECT_EQ(port.counters().disconnects, 1u);
  // Further calls answer kClosed without counting another disconnect.
  EXPECT_EQ(port.read(b).status, IoStatus::kClosed);
  EXPECT_EQ(port.write(b).status, IoStatus::kClosed);
  EXPECT_EQ(port.counters().disconnects, 1u);
}

TEST(SerialPort, MasterClosedIsSeenByWriteToo) {
  Pty pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(portConfig(pty.slave_path)).ok());
  pty.closeMaster();
  std::array<std::uint8_t, 64> b{};
  const exec::IoResult r = port.write(b);
  EXPECT_EQ(r.status, IoStatus::kClosed);
  EXPECT_EQ(port.counters().disconnects, 1u);
}

class TempDir {
 public:
  TempDir() {
    char templ[] = "/tmp/gatsbi-serial-XXXXXX";
    const char* p = ::mkdtemp(templ);
    path_ = p != nullptr ? p : "";
  }
  ~TempDir() {
    if (!path_.empty()) {
      ::unlink((path_ + "/ttyACM-test").c_str());
      ::unlink((path_ + "/ttyACM-test.new").c_str());
      ::rmdir(path_.c_str());
    }
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Re-points `link` at `target` atomically (what udev does when an adapter is replugged).
bool pointLink(const std::string& link, const std::string& target) {
  const std::string tmp = link + ".new";
  ::unlink(tmp.c_str());
  return ::symlink(target.c_str(), tmp.c_str()) == 0 && ::rename(tmp.c_str(), link.c_str()) == 0;
}

TEST(SerialPort, ReplugThroughARepointedSymlinkReconnects) {
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  const std::string link = dir.path() + "/ttyACM-test";
  Pty first;
  ASSERT_TRUE(first.open());
  ASSERT_TRUE(pointLink(link, first.slave_path));

  SerialPort port;
  SerialConfig config = portConfig(link);
  config.reopen_interval_us = 500'000;
  ASSERT_TRUE(port.open(config).ok());
  EXPECT_TRUE(port.maintain(0));  // open: nothing to do
  EXPECT_EQ(port.counters().open_attempts, 1u);

  // Unplug: the adapter's node disappears with its driver.
  first.closeMaster();
  std::array<std::uint8_t, 64> b{};
  EXPECT_EQ(port.read(b).status, IoStatus::kClosed);
  ::unlink(link.c_str());

  // Retries are immediate once, then at most one per interval; each fails fast (no node).
  exec::TimeUs now_us = 1'000'000;
  EXPECT_FALSE(port.maintain(now_us));
  EXPECT_EQ(port.counters().open_attempts, 2u);
  EXPECT_EQ(port.lastOpenResult().error, SerialOpenError::kOpen);
  for (int i = 0; i < 49; ++i) {
    now_us += 10'000;  // a 100 Hz task
    EXPECT_FALSE(port.maintain(now_us));
  }
  EXPECT_EQ(port.counters().open_attempts, 2u) << "retried faster than the interval";
  now_us += 10'000;
  EXPECT_FALSE(port.maintain(now_us));
  EXPECT_EQ(port.counters().open_attempts, 3u);
  EXPECT_EQ(port.counters().reconnects, 0u);

  // Replug: a new pty appears under the same name.
  Pty second;
  ASSERT_TRUE(second.open());
  ASSERT_TRUE(pointLink(link, second.slave_path));
  now_us += 100'000;
  EXPECT_FALSE(port.maintain(now_us));  // too soon after the last attempt
  now_us += 500'000;
  EXPECT_TRUE(port.maintain(now_us));
  EXPECT_TRUE(port.isOpen());
  EXPECT_EQ(port.counters().reconnects, 1u);
  EXPECT_EQ(port.counters().disconnects, 1u);

  // The new link carries bytes both ways.
  const std::vector<std::uint8_t> hello = {'h', 'e', 'l', 'l', 'o'};
  ASSERT_TRUE(masterWriteAll(second.master, hello));
  EXPECT_EQ(portReadExactly(port, hello.size(), 64), hello);
  const std::array<std::uint8_t, 3> reply = {1, 2, 3};
  EXPECT_EQ(port.write(reply).status, IoStatus::kOk);
  ASSERT_TRUE(waitReadable(second.master));
  std::array<std::uint8_t, 8> got{};
  EXPECT_EQ(::read(second.master, got.data(), got.size()), 3);
  EXPECT_EQ(got[2], 3);
}

TEST(SerialPort, ADeviceAbsentAtStartIsPickedUpLater) {
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  const std::string link = dir.path() + "/ttyACM-test";
  SerialPort port;
  EXPECT_EQ(port.open(portConfig(link)).error, SerialOpenError::kOpen);
  EXPECT_FALSE(port.maintain(0));
  Pty pty;
  ASSERT_TRUE(pty.open());
  ASSERT_TRUE(pointLink(link, pty.slave_path));
  EXPECT_TRUE(port.maintain(kSerialDefaultReopenIntervalUs));
  EXPECT_EQ(port.counters().reconnects, 0u);  // a first connection, not a reconnect
  EXPECT_EQ(port.counters().open_failures, 2u);
}

}  // namespace
}  // namespace gatsbi::linux_io
