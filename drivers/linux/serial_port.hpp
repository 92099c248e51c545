#pragma once
// termios serial port implementing exec::ByteStream (the MAVLink link to the autopilot; any tty,
// including a pty in tests).
//
// Opened O_RDWR | O_NONBLOCK | O_NOCTTY | O_CLOEXEC, raw 8N1 (every cfmakeraw flag cleared
// explicitly), no flow control, CLOCAL | CREAD, VMIN = 0 and VTIME = 0, the baud rate from the
// caller (standard B-constant rates; 921600 and above where the OS defines them). The settings
// are read back and checked after tcsetattr().
//
// Never blocks: reads return what is there (kWouldBlock when nothing), writes return what the
// driver took (kWouldBlock when it took nothing; the caller keeps the rest and retries).
// The device going away — EIO / ENXIO / ENODEV, a hung-up tty (POLLHUP, or read() == 0 with
// POLLHUP set) — closes the descriptor, counts a disconnect and returns kClosed. maintain(now_us),
// called from the owning task each frame, then tries to reopen the same path at most once per
// reopen_interval_us; open() on a missing node fails at once (ENOENT), so an unplugged USB adapter
// costs one failed open() every interval and nothing else.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/exec/clock.hpp"
#include "core/exec/io.hpp"

namespace gatsbi::linux_io {

inline constexpr std::size_t kSerialMaxPathBytes = 256;  // including the terminating NUL
inline constexpr exec::TimeUs kSerialDefaultReopenIntervalUs = 500'000;

struct SerialConfig {
  std::string_view device;       // "/dev/ttyTHS1", "/dev/serial/by-id/…", a pty slave or a symlink
  std::uint32_t baud = 921600;   // bits per second; must be one of the OS's B-constant rates
  exec::TimeUs reopen_interval_us = kSerialDefaultReopenIntervalUs;
  bool exclusive = true;         // TIOCEXCL: no second opener (another process on the same port)
  bool flush_on_open = true;     // drop bytes that queued before we opened (stale frames)
};

enum class SerialOpenError : std::uint8_t {
  kNone = 0,
  kBadPath,       // empty or longer than kSerialMaxPathBytes − 1
  kBadBaud,       // not a rate this OS has a B-constant for
  kOpen,          // open() failed (ENOENT while unplugged, EACCES, EBUSY); os_errno says why
  kNotATty,       // the path is not a terminal device
  kGetAttributes,
  kSetAttributes,
  kVerify,        // tcsetattr() succeeded but the read-back settings differ (driver refused some)
};
const char* toString(SerialOpenError error);

struct SerialOpenResult {
  SerialOpenError error = SerialOpenError::kNone;
  int os_errno = 0;
  bool ok() const { return error == SerialOpenError::kNone; }
};

// The B-constant for a baud rate, or 0 when the OS has none (B0 means "hang up", never valid here).
unsigned baudConstant(std::uint32_t baud);

struct SerialCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  std::uint64_t reads = 0;             // read() system calls
  std::uint64_t writes = 0;            // write() system calls
  std::uint64_t read_would_block = 0;  // a read that found nothing
  std::uint64_t write_would_block = 0; // a write the driver took nothing of
  std::uint64_t partial_writes = 0;    // a write the driver took some but not all of
  std::uint64_t errors = 0;            // failures that did not close the port (e.g. EINTR bursts)
  std::uint64_t disconnects = 0;       // the device went away while open
  std::uint64_t reconnects = 0;        // a reopen by maintain() that succeeded after a disconnect
  std::uint64_t open_attempts = 0;
  std::uint64_t open_failures = 0;
  int last_errno = 0;
};

class SerialPort final : public exec::ByteStream {
 public:
  SerialPort() = default;
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Remembers the configuration (the path is copied) and opens the port. When the first open
  // fails the configuration is kept, so maintain() keeps trying (the adapter may appear later).
  SerialOpenResult open(const SerialConfig& config);
  // Opens the remembered path again (closing first if needed); counted as an open attempt.
  SerialOpenResult reopen();
  void close();
  bool isOpen() const { return fd_ >= 0; }

  exec::IoResult read(std::span<std::uint8_t> out) override;
  exec::IoResult write(std::span<const std::uint8_t> in) override;

  // Call every frame. While closed (and configured), tries reopen() when reopen_interval_us has
  // passed since the last attempt. Returns isOpen(). Never blocks.
  bool maintain(exec::TimeUs now_us);

  const SerialCounters& counters() const { return counters_; }
  const SerialOpenResult& lastOpenResult() const { return last_open_; }
  std::string_view device() const { return std::string_view(path_.data(), path_length_); }
  std::uint32_t baud() const { return baud_; }
  int fd() const { return fd_; }  // for poll() by an owner that wants to sleep on it

 private:
  SerialOpenResult openPath();
  // Classifies a failed read/write; returns the status to hand back (closes on disconnect).
  exec::IoStatus failure(int os_errno);
  void disconnected();
  bool hungUp() const;  // poll() says POLLHUP / POLLERR / POLLNVAL

  int fd_ = -1;
  std::array<char, kSerialMaxPathBytes> path_{};
  std::size_t path_length_ = 0;
  std::uint32_t baud_ = 0;
  unsigned speed_ = 0;
  exec::TimeUs reopen_interval_us_ = kSerialDefaultReopenIntervalUs;
  bool exclusive_ = true;
  bool flush_on_open_ = true;
  bool configured_ = false;
  bool awaiting_reconnect_ = false;  // a disconnect happened and no reopen has succeeded since
  bool have_attempt_time_ = false;
  exec::TimeUs last_attempt_us_ = 0;
  SerialOpenResult last_open_{};
  SerialCounters counters_{};
};

}  // namespace gatsbi::linux_io
