#include "drivers/linux/udp_socket.hpp"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <new>

namespace gatsbi::linux_io {
namespace {

// Room for one SO_RXQ_OVFL message (a uint32) and some slack for anything else the kernel adds.
constexpr std::size_t kControlBytes = 64;
// receive() on an empty ring tries this many recvmmsg() calls at most, so that a burst of
// rejected datagrams cannot keep one call busy.
constexpr int kMaxRefillsPerReceive = 4;

// Parses a dotted IPv4 address into network order. Empty is "not given".
bool parseIpv4(std::string_view text, std::uint32_t& out_be) {
  char buffer[INET_ADDRSTRLEN + 1] = {};
  if (text.size() >= sizeof buffer) return false;
  std::memcpy(buffer, text.data(), text.size());
  in_addr a{};
  if (::inet_pton(AF_INET, buffer, &a) != 1) return false;
  out_be = a.s_addr;
  return true;
}

int grantedReceiveBuffer(int fd) {
  int value = 0;
  socklen_t len = sizeof value;
  if (::getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &value, &len) != 0) return 0;
  return value / 2;  // the kernel doubles the request to account for its own overhead
}

}  // namespace

const char* toString(UdpOpenError error) {
  switch (error) {
    case UdpOpenError::kNone: return "ok";
    case UdpOpenError::kBadConfig: return "slot size, queue length or batch out of range";
    case UdpOpenError::kBadBindAddress: return "bind address is not a dotted IPv4 address";
    case UdpOpenError::kBadSensorAddress: return "sensor address is not a dotted IPv4 address";
    case UdpOpenError::kBadPeerAddress: return "peer address is not a dotted IPv4 address";
    case UdpOpenError::kNoMemory: return "cannot allocate the receive ring";
    case UdpOpenError::kSocket: return "socket() failed";
    case UdpOpenError::kSetOption: return "setsockopt() failed";
    case UdpOpenError::kBind: return "bind() failed";
  }
  return "unknown";
}

const char* toString(UdpReject reason) {
  switch (reason) {
    case UdpReject::kWrongSource: return "wrong_source";
    case UdpReject::kTruncated: return "truncated";
    case UdpReject::kNotIpv4: return "not_ipv4";
  }
  return "unknown";
}

std::uint64_t UdpCounters::rejectedTotal() const {
  std::uint64_t n = 0;
  for (const auto r : rejected) n += r;
  return n;
}

UdpSocket::UdpSocket() = default;

UdpSocket::~UdpSocket() { close(); }

void UdpSocket::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  head_ = 0;
  count_ = 0;
}

void UdpSocket::releaseStorage() {
  data_.reset();
  lengths_.reset();
  msgs_.reset();
  iovecs_.reset();
  names_.reset();
  controls_.reset();
  slots_ = 0;
}

UdpOpenResult UdpSocket::open(const UdpConfig& config) {
  close();
  UdpOpenResult result;
  result.receive_buffer_requested_bytes = config.receive_buffer_bytes;
  auto fail = [&](UdpOpenError e, int os_errno) {
    result.error = e;
    result.os_errno = os_errno;
    close();
    open_result_ = result;
    return result;
  };

  if (config.slot_bytes == 0 || config.slot_bytes > kUdpMaxSlotBytes || config.queue_slots == 0 ||
      config.queue_slots > kUdpMaxQueueSlots || config.batch == 0 || config.batch > kUdpMaxBatch ||
      config.receive_buffer_bytes < 0) {
    return fail(UdpOpenError::kBadConfig, 0);
  }
  std::uint32_t bind_be = 0;
  if (!parseIpv4(config.bind_address.empty() ? "0.0.0.0" : config.bind_address, bind_be)) {
    return fail(UdpOpenError::kBadBindAddress, 0);
  }
  std::uint32_t sensor_be = 0;
  if (!config.sensor_address.empty() && !parseIpv4(config.sensor_address, sensor_be)) {
    return fail(UdpOpenError::kBadSensorAddress, 0);
  }
  std::uint32_t peer_be = 0;
  if (!config.peer_address.empty() && !parseIpv4(config.peer_address, peer_be)) {
    return fail(UdpOpenError::kBadPeerAddress, 0);
  }

  // The ring is claimed here, once; a later open() with the same shape reuses it.
  if (slots_ != config.queue_slots || slot_bytes_ != config.slot_bytes) {
    releaseStorage();
    const std::size_t n = config.queue_slots;
    data_.reset(new (std::nothrow) std::uint8_t[n * config.slot_bytes]);
    lengths_.reset(new (std::nothrow) std::uint32_t[n]);
    msgs_.reset(new (std::nothrow) ::mmsghdr[n]);
    iovecs_.reset(new (std::nothrow) ::iovec[n]);
    names_.reset(new (std::nothrow) ::sockaddr_in[n]);
    controls_.reset(new (std::nothrow) std::uint8_t[n * kControlBytes]);
    if (!data_ || !lengths_ || !msgs_ || !iovecs_ || !names_ || !controls_) {
      releaseStorage();
      return fail(UdpOpenError::kNoMemory, ENOMEM);
    }
    slots_ = n;
    slot_bytes_ = config.slot_bytes;
    for (std::size_t i = 0; i < n; ++i) {
      iovecs_[i].iov_base = data_.get() + i * slot_bytes_;
      iovecs_[i].iov_len = slot_bytes_;
      std::memset(&msgs_[i], 0, sizeof(::mmsghdr));
      msgs_[i].msg_hdr.msg_name = &names_[i];
      msgs_[i].msg_hdr.msg_iov = &iovecs_[i];
      msgs_[i].msg_hdr.msg_iovlen = 1;
      msgs_[i].msg_hdr.msg_control = controls_.get() + i * kControlBytes;
    }
  }
  config_ = config;
  batch_ = config.batch;
  sensor_address_be_ = sensor_be;
  sensor_port_be_ = htons(config.sensor_port);
  filter_source_ = sensor_be != 0 || config.sensor_port != 0;
  have_peer_ = !config.peer_address.empty() && config.peer_port != 0;
  peer_address_be_ = peer_be;
  peer_port_be_ = htons(config.peer_port);
  kernel_drops_seen_ = 0;
  last_status_ = exec::IoStatus::kWouldBlock;

  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return fail(UdpOpenError::kSocket, errno);

  const int one = 1;
  if (config.reuse_address && ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) {
    return fail(UdpOpenError::kSetOption, errno);
  }
  // The kernel's own drop count, delivered with each datagram: how we learn about overflow.
  if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) {
    return fail(UdpOpenError::kSetOption, errno);
  }
  if (config.receive_buffer_bytes > 0) {
    const int want = config.receive_buffer_bytes;
    // A refused size is not fatal: the socket works with whatever the kernel grants; we report it.
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    int granted = grantedReceiveBuffer(fd_);
    if (granted < want && config.force_receive_buffer &&
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) == 0) {
      result.receive_buffer_forced = true;
      granted = grantedReceiveBuffer(fd_);
    }
    result.receive_buffer_bytes = granted;
    result.receive_buffer_clamped = granted < want;
  } else {
    result.receive_buffer_bytes = grantedReceiveBuffer(fd_);
  }

  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = bind_be;
  local.sin_port = htons(config.port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    return fail(UdpOpenError::kBind, errno);
  }
  socklen_t len = sizeof local;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &len) == 0) {
    result.local_port = ntohs(local.sin_port);
  }
  open_result_ = result;
  return result;
}

long UdpSocket::fillOnce() {
  if (count_ == slots_) return 0;
  const std::size_t tail = (head_ + count_) % slots_;
  const std::size_t contiguous = std::min(slots_ - count_, slots_ - tail);
  const std::size_t want = std::min(contiguous, batch_);
  for (std::size_t i = tail; i < tail + want; ++i) {
    msgs_[i].msg_hdr.msg_namelen = sizeof(::sockaddr_in);
    msgs_[i].msg_hdr.msg_controllen = kControlBytes;
    msgs_[i].msg_hdr.msg_flags = 0;
    msgs_[i].msg_len = 0;
  }
  ++counters_.syscalls;
  const int got = ::recvmmsg(fd_, &msgs_[tail], static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
  if (got < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) {
      ++counters_.empty_syscalls;
      last_status_ = exec::IoStatus::kWouldBlock;
    } else {
      // ECONNREFUSED (an ICMP error for an earlier send) and friends: counted; the socket stays.
      ++counters_.receive_errors;
      counters_.last_errno = e;
      last_status_ = exec::IoStatus::kError;
    }
    return -1;
  }
  last_status_ = exec::IoStatus::kOk;
  if (static_cast<std::uint64_t>(got) > counters_.max_batch) counters_.max_batch = got;

  std::size_t kept = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(got); ++i) {
    const std::size_t s = tail + i;
    ++counters_.received;
    msghdr& h = msgs_[s].msg_hdr;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        const std::uint32_t delta = drops - kernel_drops_seen_;  // modulo 2^32
        if (delta < 0x80000000u) {
          counters_.dropped += delta;
          kernel_drops_seen_ = drops;
        }
      }
    }
    if ((h.msg_flags & MSG_TRUNC) != 0) {
      ++counters_.rejected[static_cast<std::size_t>(UdpReject::kTruncated)];
      continue;
    }
    const ::sockaddr_in& from = names_[s];
    if (h.msg_namelen < sizeof(::sockaddr_in) || from.sin_family != AF_INET) {
      ++counters_.rejected[static_cast<std::size_t>(UdpReject::kNotIpv4)];
      continue;
    }
    if (filter_source_ && ((sensor_address_be_ != 0 && from.sin_addr.s_addr != sensor_address_be_) ||
                           (sensor_port_be_ != 0 && from.sin_port != sensor_port_be_))) {
      ++counters_.rejected[static_cast<std::size_t>(UdpReject::kWrongSource)];
      continue;
    }
    const std::size_t d = tail + kept;
    if (d != s) {
      // Close the gap a rejected datagram left, so the ring only ever holds accepted ones.
      std::memcpy(data_.get() + d * slot_bytes_, data_.get() + s * slot_bytes_, msgs_[s].msg_len);
    }
    lengths_[d] = msgs_[s].msg_len;
    ++kept;
    ++counters_.accepted;
  }
  count_ += kept;
  // Fewer than asked for: the kernel queue is empty now.
  kernel_drained_ = static_cast<std::size_t>(got) < want;
  return static_cast<long>(kept);
}

std::size_t UdpSocket::pump(std::size_t max_syscalls) {
  if (fd_ < 0) return 0;
  std::size_t queued = 0;
  for (std::size_t i = 0; i < max_syscalls && count_ < slots_; ++i) {
    const long got = fillOnce();
    if (got < 0) break;
    queued += static_cast<std::size_t>(got);
    if (kernel_drained_) break;
  }
  return queued;
}

exec::IoResult UdpSocket::receive(std::span<std::uint8_t> out) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  for (int attempt = 0; count_ == 0 && attempt < kMaxRefillsPerReceive; ++attempt) {
    const long got = fillOnce();
    if (got < 0) return {last_status_, 0};
    if (got == 0 && kernel_drained_) break;
  }
  if (count_ == 0) return {exec::IoStatus::kWouldBlock, 0};
  const std::size_t length = lengths_[head_];
  const std::size_t n = std::min(length, out.size());
  std::memcpy(out.data(), data_.get() + head_ * slot_bytes_, n);
  if (n < length) ++counters_.short_reads;
  head_ = (head_ + 1) % slots_;
  --count_;
  ++counters_.delivered;
  return {exec::IoStatus::kOk, n};
}

exec::IoResult UdpSocket::send(std::span<const std::uint8_t> in) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  if (!have_peer_) {
    ++counters_.send_errors;
    counters_.last_errno = EDESTADDRREQ;
    return {exec::IoStatus::kError, 0};
  }
  return sendTo(ntohl(peer_address_be_), ntohs(peer_port_be_), in);
}

exec::IoResult UdpSocket::sendTo(std::uint32_t address_host_order, std::uint16_t port,
                                 std::span<const std::uint8_t> in) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(address_host_order);
  to.sin_port = htons(port);
  const ssize_t n = ::sendto(fd_, in.data(), in.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&to), sizeof to);
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == ENOBUFS) {
      ++counters_.send_would_block;
      return {exec::IoStatus::kWouldBlock, 0};
    }
    ++counters_.send_errors;
    counters_.last_errno = e;
    return {exec::IoStatus::kError, 0};
  }
  ++counters_.sent;
  return {exec::IoStatus::kOk, static_cast<std::size_t>(n)};
}

}  // namespace gatsbi::linux_io
