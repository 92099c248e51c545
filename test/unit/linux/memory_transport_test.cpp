// drivers/sim memory transports: bounded byte pipes and datagram queues, both directions,
// hang-up, loss on overflow, and a two-thread run through the SPSC rings.
#include "drivers/sim/memory_transport.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <thread>
#include <vector>

#include "core/exec/alloc_hooks.hpp"

namespace gatsbi::sim {
namespace {

using exec::IoStatus;

std::span<const std::uint8_t> bytesOf(const char* text) {
  return {reinterpret_cast<const std::uint8_t*>(text), std::char_traits<char>::length(text)};
}

TEST(PipeByteStream, CarriesBytesBothWays) {
  PipeByteStreamPair pipe(64);
  EXPECT_EQ(pipe.a().write(bytesOf("ping")).bytes, 4u);
  EXPECT_EQ(pipe.b().write(bytesOf("pong!")).bytes, 5u);
  std::array<std::uint8_t, 16> buffer{};
  exec::IoResult r = pipe.b().read(buffer);
  ASSERT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(std::string(buffer.begin(), buffer.begin() + r.bytes), "ping");
  r = pipe.a().read(buffer);
  ASSERT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(std::string(buffer.begin(), buffer.begin() + r.bytes), "pong!");
  EXPECT_EQ(pipe.a().read(buffer).status, IoStatus::kWouldBlock);
  EXPECT_EQ(pipe.a().counters().bytes_out, 4u);
  EXPECT_EQ(pipe.a().counters().bytes_in, 5u);
  EXPECT_EQ(pipe.a().counters().read_would_block, 1u);
}

TEST(PipeByteStream, BoundedWritesArePartialThenWouldBlock) {
  PipeByteStreamPair pipe(8);
  std::array<std::uint8_t, 10> ten{};
  for (std::size_t i = 0; i < ten.size(); ++i) ten[i] = static_cast<std::uint8_t>(i);
  exec::IoResult r = pipe.a().write(ten);
  EXPECT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(r.bytes, 8u);
  EXPECT_EQ(pipe.a().counters().partial_writes, 1u);
  r = pipe.a().write(ten);
  EXPECT_EQ(r.status, IoStatus::kWouldBlock);
  EXPECT_EQ(r.bytes, 0u);
  std::array<std::uint8_t, 5> five{};
  EXPECT_EQ(pipe.b().read(five).bytes, 5u);
  EXPECT_EQ(five[4], 4);
  // The caller retries with the rest: 8..9 go in, and the ring wraps.
  r = pipe.a().write(std::span<const std::uint8_t>(ten).subspan(8));
  EXPECT_EQ(r.bytes, 2u);
  std::array<std::uint8_t, 16> rest{};
  r = pipe.b().read(rest);
  ASSERT_EQ(r.bytes, 5u);
  const std::array<std::uint8_t, 5> expected = {5, 6, 7, 8, 9};
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), rest.begin()));
}

TEST(PipeByteStream, HangUpDeliversWhatWasSentThenCloses) {
  PipeByteStreamPair pipe(32);
  ASSERT_EQ(pipe.a().write(bytesOf("bye")).bytes, 3u);
  pipe.a().close();
  EXPECT_FALSE(pipe.b().isOpen());
  EXPECT_EQ(pipe.a().write(bytesOf("x")).status, IoStatus::kClosed);
  EXPECT_EQ(pipe.b().write(bytesOf("x")).status, IoStatus::kClosed);
  std::array<std::uint8_t, 8> buffer{};
  EXPECT_EQ(pipe.b().read(buffer).bytes, 3u);
  EXPECT_EQ(pipe.b().read(buffer).status, IoStatus::kClosed);
  EXPECT_EQ(pipe.a().read(buffer).status, IoStatus::kClosed);
  pipe.reopen();
  EXPECT_TRUE(pipe.a().isOpen());
  EXPECT_EQ(pipe.a().write(bytesOf("hi")).bytes, 2u);
  EXPECT_EQ(pipe.b().read(buffer).bytes, 2u);
}

TEST(PipeByteStream, DoesNotAllocateAfterConstruction) {
  PipeByteStreamPair pipe(256);
  std::array<std::uint8_t, 100> chunk{};
  std::array<std::uint8_t, 64> buffer{};
  const std::uint64_t before = exec::allocationCount();
  for (int i = 0; i < 1000; ++i) {
    pipe.a().write(chunk);
    while (pipe.b().read(buffer).status == IoStatus::kOk) {
    }
  }
  EXPECT_EQ(exec::allocationCount(), before);
}

TEST(PipeByteStream, TwoThreadsOneEndEach) {
  PipeByteStreamPair pipe(1000);
  constexpr std::size_t kBytes = 1 << 20;
  std::uint64_t received_sum = 0;
  std::size_t received = 0;
  std::thread reader([&] {
    std::array<std::uint8_t, 333> buffer{};
    while (received < kBytes) {
      const exec::IoResult r = pipe.b().read(buffer);
      if (r.status != IoStatus::kOk) {
        std::this_thread::yield();
        continue;
      }
      for (std::size_t i = 0; i < r.bytes; ++i) {
        // Position-dependent check: any lost, duplicated or reordered byte breaks it.
        EXPECT_EQ(buffer[i], static_cast<std::uint8_t>((received + i) * 31 + 7));
        received_sum += buffer[i];
      }
      received += r.bytes;
    }
  });
  std::array<std::uint8_t, 257> chunk{};
  std::size_t sent = 0;
  std::uint64_t sent_sum = 0;
  while (sent < kBytes) {
    const std::size_t n = std::min(chunk.size(), kBytes - sent);
    for (std::size_t i = 0; i < n; ++i) chunk[i] = static_cast<std::uint8_t>((sent + i) * 31 + 7);
    const exec::IoResult r = pipe.a().write(std::span<const std::uint8_t>(chunk.data(), n));
    if (r.status != IoStatus::kOk) {
      std::this_thread::yield();
      continue;
    }
    for (std::size_t i = 0; i < r.bytes; ++i) sent_sum += chunk[i];
    sent += r.bytes;
  }
  reader.join();
  EXPECT_EQ(received, kBytes);
  EXPECT_EQ(received_sum, sent_sum);
}

TEST(MemoryDatagram, KeepsBoundariesAndOrder) {
  MemoryDatagramPair link(8, 64);
  ASSERT_EQ(link.a().send(bytesOf("one")).status, IoStatus::kOk);
  ASSERT_EQ(link.a().send(bytesOf("three")).status, IoStatus::kOk);
  ASSERT_EQ(link.b().send(bytesOf("back")).status, IoStatus::kOk);
  EXPECT_EQ(link.b().queued(), 2u);
  std::array<std::uint8_t, 64> buffer{};
  EXPECT_EQ(link.b().receive(buffer).bytes, 3u);
  EXPECT_EQ(link.b().receive(buffer).bytes, 5u);
  EXPECT_EQ(link.b().receive(buffer).status, IoStatus::kWouldBlock);
  EXPECT_EQ(link.a().receive(buffer).bytes, 4u);
  EXPECT_EQ(link.b().counters().received, 2u);
}

TEST(MemoryDatagram, FullQueueLosesLikeUdpAndOversizeIsRefused) {
  MemoryDatagramPair link(4, 16);
  for (int i = 0; i < 6; ++i) {
    const std::array<std::uint8_t, 1> d = {static_cast<std::uint8_t>(i)};
    EXPECT_EQ(link.a().send(d).status, IoStatus::kOk);
  }
  EXPECT_EQ(link.a().counters().sent, 6u);
  EXPECT_EQ(link.a().counters().lost_peer_full, 2u);
  std::array<std::uint8_t, 17> big{};
  EXPECT_EQ(link.a().send(big).status, IoStatus::kError);
  EXPECT_EQ(link.a().counters().oversize, 1u);
  std::array<std::uint8_t, 16> buffer{};
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(link.b().receive(buffer).status, IoStatus::kOk);
    EXPECT_EQ(buffer[0], i) << "the oldest are kept, the newest lost";
  }
  EXPECT_EQ(link.b().receive(buffer).status, IoStatus::kWouldBlock);
}

TEST(MemoryDatagram, ShortBufferTruncatesAndCounts) {
  MemoryDatagramPair link(4, 64);
  ASSERT_EQ(link.a().send(bytesOf("abcdefgh")).status, IoStatus::kOk);
  std::array<std::uint8_t, 3> small{};
  const exec::IoResult r = link.b().receive(small);
  EXPECT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(r.bytes, 3u);
  EXPECT_EQ(small[2], 'c');
  EXPECT_EQ(link.b().counters().short_reads, 1u);
}

TEST(MemoryDatagram, CloseAndReopen) {
  MemoryDatagramPair link(4, 64);
  link.close();
  std::array<std::uint8_t, 8> buffer{};
  EXPECT_EQ(link.a().send(bytesOf("x")).status, IoStatus::kClosed);
  EXPECT_EQ(link.b().receive(buffer).status, IoStatus::kClosed);
  link.reopen();
  EXPECT_EQ(link.a().send(bytesOf("x")).status, IoStatus::kOk);
  EXPECT_EQ(link.b().receive(buffer).bytes, 1u);
}

TEST(MemoryDatagram, DoesNotAllocateAfterConstruction) {
  MemoryDatagramPair link(16, 1248);
  std::array<std::uint8_t, 1206> packet{};
  std::array<std::uint8_t, 2048> buffer{};
  const std::uint64_t before = exec::allocationCount();
  for (int i = 0; i < 1000; ++i) {
    link.a().send(packet);
    link.b().receive(buffer);
  }
  EXPECT_EQ(exec::allocationCount(), before);
}

}  // namespace
}  // namespace gatsbi::sim
