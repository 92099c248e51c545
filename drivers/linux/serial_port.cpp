#include "drivers/linux/serial_port.hpp"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>

namespace gatsbi::linux_io {
namespace {

// A read or write interrupted by a signal is retried this many times before it is reported.
constexpr int kMaxEintrRetries = 2;

bool isDisconnect(int e) {
  // EIO: hung-up tty / pty whose master closed; ENXIO, ENODEV: the device node lost its driver
  // (USB adapter unplugged); EBADF would be our own bug but leaves nothing to read either.
  return e == EIO || e == ENXIO || e == ENODEV || e == EBADF;
}

}  // namespace

const char* toString(SerialOpenError error) {
  switch (error) {
    case SerialOpenError::kNone: return "ok";
    case SerialOpenError::kBadPath: return "device path empty or too long";
    case SerialOpenError::kBadBaud: return "baud rate not supported by this OS";
    case SerialOpenError::kOpen: return "open() failed";
    case SerialOpenError::kNotATty: return "not a terminal device";
    case SerialOpenError::kGetAttributes: return "tcgetattr() failed";
    case SerialOpenError::kSetAttributes: return "tcsetattr() failed";
    case SerialOpenError::kVerify: return "the driver did not take the raw-mode settings";
  }
  return "unknown";
}

unsigned baudConstant(std::uint32_t baud) {
  switch (baud) {
    case 50: return B50;
    case 75: return B75;
    case 110: return B110;
    case 134: return B134;
    case 150: return B150;
    case 200: return B200;
    case 300: return B300;
    case 600: return B600;
    case 1200: return B1200;
    case 1800: return B1800;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
#ifdef B460800
    case 460800: return B460800;
#endif
#ifdef B500000
    case 500000: return B500000;
#endif
#ifdef B576000
    case 576000: return B576000;
#endif
#ifdef B921600
    case 921600: return B921600;
#endif
#ifdef B1000000
    case 1000000: return B1000000;
#endif
#ifdef B1152000
    case 1152000: return B1152000;
#endif
#ifdef B1500000
    case 1500000: return B1500000;
#endif
#ifdef B2000000
    case 2000000: return B2000000;
#endif
#ifdef B2500000
    case 2500000: return B2500000;
#endif
#ifdef B3000000
    case 3000000: return B3000000;
#endif
#ifdef B3500000
    case 3500000: return B3500000;
#endif
#ifdef B4000000
    case 4000000: return B4000000;
#endif
    default: return 0;
  }
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ < 0) return;
  if (exclusive_) (void)::ioctl(fd_, TIOCNXCL);
  ::close(fd_);
  fd_ = -1;
}

SerialOpenResult SerialPort::open(const SerialConfig& config) {
  close();
  configured_ = false;
  awaiting_reconnect_ = false;
  have_attempt_time_ = false;
  if (config.device.empty() || config.device.size() >= path_.size()) {
    last_open_ = {SerialOpenError::kBadPath, 0};
    return last_open_;
  }
  const unsigned speed = baudConstant(config.baud);
  if (speed == 0) {
    last_open_ = {SerialOpenError::kBadBaud, 0};
    return last_open_;
  }
  std::memcpy(path_.data(), config.device.data(), config.device.size());
  path_[config.device.size()] = '\0';
  path_length_ = config.device.size();
  baud_ = config.baud;
  speed_ = speed;
  reopen_interval_us_ = config.reopen_interval_us > 0 ? config.reopen_interval_us : 0;
  exclusive_ = config.exclusive;
  flush_on_open_ = config.flush_on_open;
  configured_ = true;
  ++counters_.open_attempts;
  last_open_ = openPath();
  if (!last_open_.ok()) ++counters_.open_failures;
  return last_open_;
}

SerialOpenResult SerialPort::reopen() {
  if (!configured_) {
    last_open_ = {SerialOpenError::kBadPath, 0};
    return last_open_;
  }
  close();
  ++counters_.open_attempts;
  last_open_ = openPath();
  if (!last_open_.ok()) {
    ++counters_.open_failures;
  } else if (awaiting_reconnect_) {
    awaiting_reconnect_ = false;
    ++counters_.reconnects;
  }
  return last_open_;
}

bool SerialPort::maintain(exec::TimeUs now_us) {
  if (fd_ >= 0) return true;
  if (!configured_) return false;
  // A time before the last attempt (a caller that changed clocks) counts as "interval passed".
  if (have_attempt_time_ && now_us >= last_attempt_us_ &&
      now_us - last_attempt_us_ < reopen_interval_us_) {
    return false;
  }
  have_attempt_time_ = true;
  last_attempt_us_ = now_us;
  return reopen().ok();
}

SerialOpenResult SerialPort::openPath() {
  const int fd = ::open(path_.data(), O_RDWR | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    counters_.last_errno = errno;
    return {SerialOpenError::kOpen, errno};
  }
  auto fail = [&](SerialOpenError e, int os_errno) {
    ::close(fd);
    counters_.last_errno = os_errno;
    return SerialOpenResult{e, os_errno};
  };
  if (::isatty(fd) != 1) return fail(SerialOpenError::kNotATty, ENOTTY);
  // Not fatal: without it a second opener could interleave bytes, but the link still works.
  if (exclusive_) (void)::ioctl(fd, TIOCEXCL);

  termios t{};
  if (::tcgetattr(fd, &t) != 0) return fail(SerialOpenError::kGetAttributes, errno);
  // What cfmakeraw() does, spelled out, plus no flow control and the receiver on.
  t.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL |
                                      IXON | IXOFF | IXANY | INPCK | IMAXBEL);
  t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
  t.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  // HUPCL cleared: a reopen must not pulse DTR (some autopilot USB bridges reset on it).
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | HUPCL);
  t.c_cflag |= static_cast<tcflag_t>(CS8 | CREAD | CLOCAL);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, static_cast<speed_t>(speed_)) != 0 ||
      ::cfsetospeed(&t, static_cast<speed_t>(speed_)) != 0) {
    return fail(SerialOpenError::kSetAttributes, errno);
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return fail(SerialOpenError::kSetAttributes, errno);

  // tcsetattr() succeeds when any of the changes took; read back and check the ones we rely on.
  termios got{};
  if (::tcgetattr(fd, &got) != 0) return fail(SerialOpenError::kGetAttributes, errno);
  const bool raw = (got.c_lflag & (ECHO | ICANON | ISIG | IEXTEN)) == 0 &&
                   (got.c_iflag & (IXON | IXOFF | ICRNL | INLCR | IGNCR | ISTRIP)) == 0 &&
                   (got.c_oflag & OPOST) == 0 && (got.c_cflag & CSIZE) == CS8 &&
                   (got.c_cflag & (PARENB | CSTOPB | CRTSCTS)) == 0 && got.c_cc[VMIN] == 0 &&
                   got.c_cc[VTIME] == 0 && ::cfgetospeed(&got) == static_cast<speed_t>(speed_) &&
                   ::cfgetispeed(&got) == static_cast<speed_t>(speed_);
  if (!raw) return fail(SerialOpenError::kVerify, 0);
  if (flush_on_open_) (void)::tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  return {};
}

void SerialPort::disconnected() {
  close();
  ++counters_.disconnects;
  awaiting_reconnect_ = true;
  // The first maintain() after a disconnect tries at once; after that, once per interval.
  have_attempt_time_ = false;
}

bool SerialPort::hungUp() const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
}

exec::IoStatus SerialPort::failure(int os_errno) {
  counters_.last_errno = os_errno;
  if (isDisconnect(os_errno)) {
    disconnected();
    return exec::IoStatus::kClosed;
  }
  ++counters_.errors;
  return exec::IoStatus::kError;
}

exec::IoResult SerialPort::read(std::span<std::uint8_t> out) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  if (out.empty()) return {exec::IoStatus::kOk, 0};
  for (int attempt = 0;; ++attempt) {
    ++counters_.reads;
    const ssize_t n = ::read(fd_, out.data(), out.size());
    if (n > 0) {
      counters_.bytes_in += static_cast<std::uint64_t>(n);
      return {exec::IoStatus::kOk, static_cast<std::size_t>(n)};
    }
    if (n == 0) {
      // With VMIN = VTIME = 0 a tty returns 0 both when it is idle and when it has hung up.
      if (hungUp()) {
        disconnected();
        return {exec::IoStatus::kClosed, 0};
      }
      ++counters_.read_would_block;
      return {exec::IoStatus::kWouldBlock, 0};
    }
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK) {
      ++counters_.read_would_block;
      return {exec::IoStatus::kWouldBlock, 0};
    }
    if (e == EINTR && attempt < kMaxEintrRetries) continue;
    return {failure(e), 0};
  }
}

exec::IoResult SerialPort::write(std::span<const std::uint8_t> in) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  if (in.empty()) return {exec::IoStatus::kOk, 0};
  for (int attempt = 0;; ++attempt) {
    ++counters_.writes;
    const ssize_t n = ::write(fd_, in.data(), in.size());
    if (n > 0) {
      counters_.bytes_out += static_cast<std::uint64_t>(n);
      if (static_cast<std::size_t>(n) < in.size()) ++counters_.partial_writes;
      return {exec::IoStatus::kOk, static_cast<std::size_t>(n)};
    }
    const int e = n == 0 ? EAGAIN : errno;
    if (e == EAGAIN || e == EWOULDBLOCK) {
      ++counters_.write_would_block;
      return {exec::IoStatus::kWouldBlock, 0};
    }
    if (e == EINTR && attempt < kMaxEintrRetries) continue;
    return {failure(e), 0};
  }
}

}  // namespace gatsbi::linux_io
