#pragma once
// UDP/IPv4 endpoint implementing exec::Datagram for the VLP-16 (data port 2368, position port 8308)
// and for test emulators.
//
// Receive path: non-blocking; recvmmsg() pulls up to `batch` datagrams per system call into a
// bounded ring of fixed-size slots claimed once at open(), so receiving never allocates.
// receive() hands out one queued datagram per call and refills the ring only when it is empty;
// pump() lets the owner pull everything the kernel holds (up to the ring's free space) in one go.
//
// Filtering and accounting, per datagram:
//  - from another address than the configured sensor: rejected (kWrongSource), never queued;
//  - larger than a slot (MSG_TRUNC): rejected (kTruncated), never queued;
//  - dropped: the ring never overwrites, so a slow consumer leaves datagrams in the kernel buffer
//    and what the kernel then discards is counted from SO_RXQ_OVFL (the socket's own drop count,
//    carried on the next datagram that does get through — exact, but only learnt then).
// SO_RCVBUF is sized for bursts; the kernel may clamp it (net.core.rmem_max): open() reports the
// size granted, and SO_RCVBUFFORCE is tried when the process is allowed to exceed the limit.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "core/exec/io.hpp"

// OS types, kept out of this header (complete in udp_socket.cpp).
struct mmsghdr;
struct iovec;
struct sockaddr_in;

namespace gatsbi::linux_io {

inline constexpr std::size_t kUdpDefaultSlotBytes = 2048;     // a VLP-16 data packet is 1206 B
inline constexpr std::size_t kUdpDefaultQueueSlots = 256;     // ~57 ms of dual-return data at 3×
inline constexpr std::size_t kUdpDefaultBatch = 64;           // datagrams per recvmmsg()
inline constexpr int kUdpDefaultReceiveBufferBytes = 4 << 20; // ~1.2 s of dual-return data
inline constexpr std::size_t kUdpMaxQueueSlots = 65536;
inline constexpr std::size_t kUdpMaxSlotBytes = 65536;
inline constexpr std::size_t kUdpMaxBatch = 1024;

struct UdpConfig {
  std::string_view bind_address = "0.0.0.0";  // dotted IPv4 (lidar.bind_address)
  std::uint16_t port = 0;                     // 0 = an ephemeral port (tests, emulators)
  // Only datagrams from this address are accepted (lidar.sensor_address). Empty or "0.0.0.0"
  // accepts every source. sensor_port 0 accepts any source port.
  std::string_view sensor_address = "";
  std::uint16_t sensor_port = 0;
  // Destination of send(); empty = none (send() then returns kError). Emulators and tests only.
  std::string_view peer_address = "";
  std::uint16_t peer_port = 0;
  std::size_t slot_bytes = kUdpDefaultSlotBytes;    // largest datagram accepted
  std::size_t queue_slots = kUdpDefaultQueueSlots;  // ring capacity, datagrams
  std::size_t batch = kUdpDefaultBatch;             // datagrams per recvmmsg() at most
  int receive_buffer_bytes = kUdpDefaultReceiveBufferBytes;  // 0 = leave the kernel default
  // When net.core.rmem_max clamps the request, try SO_RCVBUFFORCE (needs CAP_NET_ADMIN).
  bool force_receive_buffer = true;
  bool reuse_address = false;  // SO_REUSEADDR (a restarted executive rebinding at once)
};

enum class UdpOpenError : std::uint8_t {
  kNone = 0,
  kBadConfig,         // zero or over-limit slot, queue or batch size
  kBadBindAddress,
  kBadSensorAddress,
  kBadPeerAddress,
  kNoMemory,          // the ring could not be allocated
  kSocket,            // socket() failed; os_errno says why
  kSetOption,         // a socket option other than the buffer size was refused
  kBind,              // bind() failed (port in use, address not local); os_errno says why
};
const char* toString(UdpOpenError error);

struct UdpOpenResult {
  UdpOpenError error = UdpOpenError::kNone;
  int os_errno = 0;
  int receive_buffer_requested_bytes = 0;
  // What the kernel granted, as the application sees it (getsockopt reports twice the
  // setsockopt value because it counts bookkeeping; we halve it back).
  int receive_buffer_bytes = 0;
  bool receive_buffer_clamped = false;  // granted < requested (raise net.core.rmem_max)
  bool receive_buffer_forced = false;   // SO_RCVBUFFORCE was used (CAP_NET_ADMIN)
  std::uint16_t local_port = 0;         // the bound port (useful with port 0)
  bool ok() const { return error == UdpOpenError::kNone; }
};

// Why a received datagram was not queued. Values index UdpCounters::rejected.
enum class UdpReject : std::uint8_t {
  kWrongSource = 0,  // not from the configured sensor address / port
  kTruncated,        // larger than a slot (MSG_TRUNC)
  kNotIpv4,          // a source address that is not AF_INET (cannot happen on an AF_INET socket)
};
inline constexpr std::size_t kUdpRejectCount = 3;
const char* toString(UdpReject reason);

struct UdpCounters {
  std::uint64_t received = 0;   // datagrams taken from the kernel
  std::uint64_t accepted = 0;   // queued for receive()
  std::array<std::uint64_t, kUdpRejectCount> rejected{};  // by UdpReject
  std::uint64_t dropped = 0;    // discarded by the kernel (receive buffer full), from SO_RXQ_OVFL
  std::uint64_t delivered = 0;  // handed out by receive()
  std::uint64_t short_reads = 0;  // receive() buffer smaller than the datagram: truncated copy
  std::uint64_t syscalls = 0;     // recvmmsg() calls, including empty ones
  std::uint64_t empty_syscalls = 0;  // recvmmsg() calls that found nothing (EAGAIN)
  std::uint64_t max_batch = 0;       // most datagrams one recvmmsg() returned
  std::uint64_t receive_errors = 0;  // recvmmsg() failures other than EAGAIN / EINTR
  std::uint64_t sent = 0;
  std::uint64_t send_would_block = 0;
  std::uint64_t send_errors = 0;
  int last_errno = 0;
  std::uint64_t rejectedTotal() const;
};

class UdpSocket final : public exec::Datagram {
 public:
  UdpSocket();
  ~UdpSocket() override;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Creates, sizes and binds the socket and claims the ring. Any earlier socket is closed first.
  UdpOpenResult open(const UdpConfig& config);
  void close();
  bool isOpen() const { return fd_ >= 0; }

  // One datagram per call: kOk with its size (copied, truncated to out.size() if it does not
  // fit, counted as a short read), kWouldBlock when nothing is queued or waiting in the kernel,
  // kError on a socket error (counted; the socket stays usable), kClosed when not open.
  exec::IoResult receive(std::span<std::uint8_t> out) override;
  // To the configured peer. kWouldBlock when the send buffer is full (nothing sent).
  exec::IoResult send(std::span<const std::uint8_t> in) override;
  // To an explicit IPv4 destination (host byte order address), for emulators.
  exec::IoResult sendTo(std::uint32_t address_host_order, std::uint16_t port,
                        std::span<const std::uint8_t> in);

  // Pulls datagrams from the kernel into free ring slots, at most max_syscalls recvmmsg() calls;
  // stops early when the kernel is empty or the ring is full. Returns how many were queued.
  std::size_t pump(std::size_t max_syscalls = 1);

  std::size_t queued() const { return count_; }
  std::size_t capacity() const { return slots_; }
  const UdpCounters& counters() const { return counters_; }
  const UdpOpenResult& openResult() const { return open_result_; }
  std::uint16_t localPort() const { return open_result_.local_port; }
  int fd() const { return fd_; }  // for poll()/epoll by an owner that wants to sleep on it

 private:
  // One recvmmsg() into the free slots after the tail; returns datagrams queued, or -1 with
  // last_status_ set when the kernel had nothing or failed.
  long fillOnce();
  void releaseStorage();

  int fd_ = -1;
  UdpConfig config_{};
  UdpOpenResult open_result_{};
  std::uint32_t sensor_address_be_ = 0;  // network order; 0 = any
  std::uint16_t sensor_port_be_ = 0;
  bool filter_source_ = false;
  bool have_peer_ = false;
  std::uint32_t peer_address_be_ = 0;
  std::uint16_t peer_port_be_ = 0;

  // Ring: slot i owns bytes [i * slot_bytes_, (i + 1) * slot_bytes_) of data_, its length in
  // lengths_[i]; queued datagrams are head_ .. head_ + count_ (mod slots_).
  std::size_t slot_bytes_ = 0;
  std::size_t slots_ = 0;
  std::size_t batch_ = 0;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::unique_ptr<std::uint8_t[]> data_;
  std::unique_ptr<std::uint32_t[]> lengths_;
  // recvmmsg bookkeeping, one entry per slot.
  std::unique_ptr<::mmsghdr[]> msgs_;
  std::unique_ptr<::iovec[]> iovecs_;
  std::unique_ptr<::sockaddr_in[]> names_;
  std::unique_ptr<std::uint8_t[]> controls_;  // kControlBytes per slot (SO_RXQ_OVFL)
  std::uint32_t kernel_drops_seen_ = 0;       // last SO_RXQ_OVFL value (wraps at 2^32)
  exec::IoStatus last_status_ = exec::IoStatus::kWouldBlock;
  bool kernel_drained_ = false;  // the last recvmmsg() returned fewer than it asked for
  UdpCounters counters_{};
};

}  // namespace gatsbi::linux_io
