// UdpSocket on loopback: source filtering (127.0.0.1 vs 127.0.0.2, both local on Linux),
// truncation, kernel-side overflow counted through SO_RXQ_OVFL, the bounded ring, batching, and
// no allocation per datagram.
#include "drivers/linux/udp_socket.hpp"

#include <gtest/gtest.h>
#include <poll.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "core/exec/alloc_hooks.hpp"

namespace gatsbi::linux_io {
namespace {

using exec::IoStatus;
constexpr std::uint32_t kLoopback1 = 0x7F000001;  // 127.0.0.1
constexpr int kGenerousTimeoutMs = 2000;

UdpConfig receiverConfig() {
  UdpConfig c;
  c.bind_address = "127.0.0.1";
  c.port = 0;
  c.sensor_address = "127.0.0.1";
  return c;
}

UdpOpenResult openSender(UdpSocket& s, const char* address, std::uint16_t peer_port) {
  UdpConfig c;
  c.bind_address = address;
  c.peer_address = "127.0.0.1";
  c.peer_port = peer_port;
  return s.open(c);
}

// Drains until `want` datagrams were delivered or the (generous) timeout passes.
std::size_t receiveAtLeast(UdpSocket& s, std::size_t want,
                           std::vector<std::vector<std::uint8_t>>* out = nullptr,
                           int timeout_ms = kGenerousTimeoutMs) {
  std::array<std::uint8_t, 4096> buffer{};
  std::size_t got = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (got < want && std::chrono::steady_clock::now() < deadline) {
    const exec::IoResult r = s.receive(buffer);
    if (r.status == IoStatus::kOk) {
      ++got;
      if (out != nullptr) out->emplace_back(buffer.begin(), buffer.begin() + r.bytes);
      continue;
    }
    pollfd p{s.fd(), POLLIN, 0};
    ::poll(&p, 1, 20);
  }
  return got;
}

// Pulls from the kernel into the ring until pred() holds or the (generous) timeout passes.
template <typename Pred>
bool pumpUntil(UdpSocket& s, Pred pred) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kGenerousTimeoutMs);
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    if (s.pump(1) == 0) {
      pollfd p{s.fd(), POLLIN, 0};
      ::poll(&p, 1, 5);
    }
  }
  return true;
}

// Lets loopback delivery finish (it completes in softirq context, normally before sendto returns).
void settle() { std::this_thread::sleep_for(std::chrono::milliseconds(30)); }

std::vector<std::uint8_t> payload(std::size_t n, std::uint8_t tag) {
  std::vector<std::uint8_t> p(n, tag);
  if (n > 0) p[0] = tag;
  return p;
}

TEST(UdpSocket, OpenReportsThePortAndTheBufferItGot) {
  UdpSocket s;
  const UdpOpenResult r = s.open(receiverConfig());
  ASSERT_TRUE(r.ok()) << toString(r.error) << " errno " << r.os_errno;
  EXPECT_NE(r.local_port, 0);
  EXPECT_GT(r.receive_buffer_bytes, 0);
  EXPECT_EQ(r.receive_buffer_clamped, r.receive_buffer_bytes < r.receive_buffer_requested_bytes);
  EXPECT_EQ(s.capacity(), kUdpDefaultQueueSlots);
}

TEST(UdpSocket, ClampWithoutForceIsReported) {
  UdpConfig c = receiverConfig();
  c.receive_buffer_bytes = 1 << 30;  // far above any sane net.core.rmem_max
  c.force_receive_buffer = false;
  UdpSocket s;
  const UdpOpenResult r = s.open(c);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.receive_buffer_clamped);
  EXPECT_FALSE(r.receive_buffer_forced);
  EXPECT_LT(r.receive_buffer_bytes, c.receive_buffer_bytes);
}

TEST(UdpSocket, BadConfigurationIsAValue) {
  UdpSocket s;
  UdpConfig c = receiverConfig();
  c.bind_address = "not-an-address";
  EXPECT_EQ(s.open(c).error, UdpOpenError::kBadBindAddress);
  c = receiverConfig();
  c.sensor_address = "192.168.1.300";
  EXPECT_EQ(s.open(c).error, UdpOpenError::kBadSensorAddress);
  c = receiverConfig();
  c.queue_slots = 0;
  EXPECT_EQ(s.open(c).error, UdpOpenError::kBadConfig);
  c = receiverConfig();
  c.bind_address = "192.0.2.1";  // TEST-NET-1: not a local address
  const UdpOpenResult r = s.open(c);
  EXPECT_EQ(r.error, UdpOpenError::kBind);
  EXPECT_NE(r.os_errno, 0);
  EXPECT_FALSE(s.isOpen());
  std::array<std::uint8_t, 16> b{};
  EXPECT_EQ(s.receive(b).status, IoStatus::kClosed);
  EXPECT_EQ(s.send(b).status, IoStatus::kClosed);
}

TEST(UdpSocket, EmptySocketWouldBlock) {
  UdpSocket s;
  ASSERT_TRUE(s.open(receiverConfig()).ok());
  std::array<std::uint8_t, 64> b{};
  EXPECT_EQ(s.receive(b).status, IoStatus::kWouldBlock);
  EXPECT_EQ(s.counters().syscalls, 1u);
  EXPECT_EQ(s.counters().empty_syscalls, 1u);
}

TEST(UdpSocket, AcceptsTheSensorAddressAndRejectsOthers) {
  UdpSocket rx;
  const UdpOpenResult rr = rx.open(receiverConfig());
  ASSERT_TRUE(rr.ok());
  UdpSocket sensor, stranger;
  const UdpOpenResult ra = openSender(sensor, "127.0.0.1", rr.local_port);
  const UdpOpenResult rb = openSender(stranger, "127.0.0.2", rr.local_port);
  ASSERT_TRUE(ra.ok());
  ASSERT_TRUE(rb.ok()) << "127.0.0.2 not bindable: errno " << rb.os_errno;

  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(sensor.send(payload(100, 0xA0)).status, IoStatus::kOk);
    ASSERT_EQ(stranger.send(payload(100, 0xB0)).status, IoStatus::kOk);
  }
  ASSERT_TRUE(pumpUntil(rx, [&] { return rx.counters().received == 20; }));
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_EQ(receiveAtLeast(rx, 10, &got), 10u);
  std::array<std::uint8_t, 256> b{};
  EXPECT_EQ(rx.receive(b).status, IoStatus::kWouldBlock);
  for (const auto& d : got) {
    ASSERT_EQ(d.size(), 100u);
    EXPECT_EQ(d[0], 0xA0);
  }
  const UdpCounters& c = rx.counters();
  EXPECT_EQ(c.received, 20u);
  EXPECT_EQ(c.accepted, 10u);
  EXPECT_EQ(c.delivered, 10u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(UdpReject::kWrongSource)], 10u);
  EXPECT_EQ(c.rejectedTotal(), 10u);
  EXPECT_EQ(c.dropped, 0u);
}

TEST(UdpSocket, SourcePortFilter) {
  UdpSocket rx;
  UdpConfig c = receiverConfig();
  UdpSocket a, b;
  ASSERT_TRUE(openSender(a, "127.0.0.1", 0).ok());
  ASSERT_TRUE(openSender(b, "127.0.0.1", 0).ok());
  c.sensor_port = a.localPort();
  ASSERT_TRUE(rx.open(c).ok());
  ASSERT_EQ(a.sendTo(kLoopback1, rx.localPort(), payload(10, 1)).status, IoStatus::kOk);
  ASSERT_EQ(b.sendTo(kLoopback1, rx.localPort(), payload(10, 2)).status, IoStatus::kOk);
  ASSERT_TRUE(pumpUntil(rx, [&] { return rx.counters().received == 2; }));
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_EQ(receiveAtLeast(rx, 1, &got), 1u);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0][0], 1);
  EXPECT_EQ(rx.counters().rejected[static_cast<std::size_t>(UdpReject::kWrongSource)], 1u);
}

TEST(UdpSocket, OversizeDatagramsAreCountedAndNotQueued) {
  UdpSocket rx;
  UdpConfig c = receiverConfig();
  c.slot_bytes = 256;
  const UdpOpenResult rr = rx.open(c);
  ASSERT_TRUE(rr.ok());
  UdpSocket tx;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  ASSERT_EQ(tx.send(payload(300, 1)).status, IoStatus::kOk);  // over the slot
  ASSERT_EQ(tx.send(payload(256, 2)).status, IoStatus::kOk);  // exactly a slot
  ASSERT_EQ(tx.send(payload(100, 3)).status, IoStatus::kOk);
  ASSERT_TRUE(pumpUntil(rx, [&] { return rx.counters().received == 3; }));
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_EQ(receiveAtLeast(rx, 2, &got), 2u);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].size(), 256u);
  EXPECT_EQ(got[0][0], 2);
  EXPECT_EQ(got[1].size(), 100u);
  EXPECT_EQ(rx.counters().rejected[static_cast<std::size_t>(UdpReject::kTruncated)], 1u);
  EXPECT_EQ(rx.counters().accepted, 2u);
}

TEST(UdpSocket, SmallCallerBufferIsAShortRead) {
  UdpSocket rx;
  const UdpOpenResult rr = rx.open(receiverConfig());
  ASSERT_TRUE(rr.ok());
  UdpSocket tx;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  ASSERT_EQ(tx.send(payload(200, 7)).status, IoStatus::kOk);
  settle();
  std::array<std::uint8_t, 50> small{};
  exec::IoResult r{IoStatus::kWouldBlock, 0};
  for (int i = 0; i < 100 && r.status != IoStatus::kOk; ++i) {
    r = rx.receive(small);
    if (r.status != IoStatus::kOk) settle();
  }
  EXPECT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(r.bytes, 50u);
  EXPECT_EQ(rx.counters().short_reads, 1u);
}

TEST(UdpSocket, KernelOverflowIsCountedAsDropped) {
  UdpSocket rx;
  UdpConfig c = receiverConfig();
  c.receive_buffer_bytes = 1;  // the kernel's minimum: a couple of datagrams
  c.force_receive_buffer = false;
  const UdpOpenResult rr = rx.open(c);
  ASSERT_TRUE(rr.ok());
  UdpSocket tx;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  constexpr std::size_t kSent = 200;
  for (std::size_t i = 0; i < kSent; ++i) ASSERT_EQ(tx.send(payload(1000, 1)).status, IoStatus::kOk);
  settle();
  // Everything that got through is queued by now; the rest was dropped.
  std::size_t got = receiveAtLeast(rx, kSent, nullptr, 100);
  EXPECT_LT(got, kSent);
  // The socket's drop count rides on the next datagram that gets through.
  ASSERT_EQ(tx.send(payload(1000, 2)).status, IoStatus::kOk);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kGenerousTimeoutMs);
  while (got + rx.counters().dropped < kSent + 1 && std::chrono::steady_clock::now() < deadline) {
    got += receiveAtLeast(rx, 1, nullptr, 20);
  }
  EXPECT_GT(rx.counters().dropped, 0u);
  EXPECT_EQ(got + rx.counters().dropped, kSent + 1);
  EXPECT_EQ(rx.counters().received, got);
}

TEST(UdpSocket, FullRingLeavesDatagramsInTheKernel) {
  UdpSocket rx;
  UdpConfig c = receiverConfig();
  c.queue_slots = 4;
  c.batch = 3;  // not a divisor of the ring: exercises the wrap
  const UdpOpenResult rr = rx.open(c);
  ASSERT_TRUE(rr.ok());
  UdpSocket tx;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  for (std::uint8_t i = 0; i < 10; ++i) ASSERT_EQ(tx.send(payload(64, i)).status, IoStatus::kOk);
  ASSERT_TRUE(pumpUntil(rx, [&] { return rx.queued() == 4; }));
  EXPECT_EQ(rx.queued(), 4u);
  EXPECT_EQ(rx.pump(10), 0u);  // full: nothing read, nothing lost
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_EQ(receiveAtLeast(rx, 10, &got), 10u);
  ASSERT_EQ(got.size(), 10u);
  for (std::uint8_t i = 0; i < 10; ++i) EXPECT_EQ(got[i][0], i) << "order kept across the wrap";
  EXPECT_EQ(rx.counters().dropped, 0u);
  EXPECT_EQ(rx.counters().accepted, 10u);
}

TEST(UdpSocket, RejectedDatagramsDoNotLeaveHolesInTheRing) {
  UdpSocket rx;
  UdpConfig c = receiverConfig();
  c.slot_bytes = 128;
  const UdpOpenResult rr = rx.open(c);
  ASSERT_TRUE(rr.ok());
  UdpSocket tx, stranger;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  ASSERT_TRUE(openSender(stranger, "127.0.0.2", rr.local_port).ok());
  for (std::uint8_t i = 0; i < 6; ++i) {
    ASSERT_EQ(tx.send(payload(20 + i, i)).status, IoStatus::kOk);
    ASSERT_EQ(stranger.send(payload(30, 0xEE)).status, IoStatus::kOk);
    ASSERT_EQ(tx.send(payload(200, 0xDD)).status, IoStatus::kOk);  // truncated
  }
  ASSERT_TRUE(pumpUntil(rx, [&] { return rx.counters().received == 18; }));
  EXPECT_EQ(rx.queued(), 6u);
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_EQ(receiveAtLeast(rx, 6, &got), 6u);
  for (std::uint8_t i = 0; i < 6; ++i) {
    ASSERT_EQ(got[i].size(), 20u + i);
    EXPECT_EQ(got[i][0], i);
  }
  EXPECT_EQ(rx.counters().rejectedTotal(), 12u);
}

TEST(UdpSocket, ReceivesInBatchesWithoutAllocating) {
  UdpSocket rx;
  const UdpOpenResult rr = rx.open(receiverConfig());
  ASSERT_TRUE(rr.ok());
  UdpSocket tx;
  ASSERT_TRUE(openSender(tx, "127.0.0.1", rr.local_port).ok());
  constexpr std::size_t kCount = 50;
  std::array<std::uint8_t, 1206> packet{};
  for (std::size_t i = 0; i < kCount; ++i) ASSERT_EQ(tx.send(packet).status, IoStatus::kOk);
  settle();
  std::array<std::uint8_t, 2048> buffer{};
  std::size_t got = 0;
  const std::uint64_t before = exec::allocationCount();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kGenerousTimeoutMs);
  while (got < kCount && std::chrono::steady_clock::now() < deadline) {
    if (rx.receive(buffer).status == IoStatus::kOk) {
      ++got;
    } else {
      pollfd p{rx.fd(), POLLIN, 0};
      ::poll(&p, 1, 5);
    }
  }
  const std::uint64_t after = exec::allocationCount();
  EXPECT_EQ(after, before) << "receive() allocated";
  EXPECT_EQ(got, kCount);
  EXPECT_GT(rx.counters().max_batch, 1u);
  EXPECT_LT(rx.counters().syscalls, kCount);
}

TEST(UdpSocket, SendWithoutPeerIsAnError) {
  UdpSocket s;
  ASSERT_TRUE(s.open(receiverConfig()).ok());
  std::array<std::uint8_t, 8> b{};
  EXPECT_EQ(s.send(b).status, IoStatus::kError);
  EXPECT_EQ(s.counters().send_errors, 1u);
}

}  // namespace
}  // namespace gatsbi::linux_io
