#pragma once
// In-memory transports for SITL and tests: the same exec::ByteStream / exec::Datagram interfaces
// the flight code gets from drivers/linux, so the protocol code under test is the flight code.
//
//  - PipeByteStreamPair: two connected PipeByteStream ends (a serial cable). Each direction is a
//    bounded byte ring claimed at construction; writes are partial when the ring is nearly full
//    and kWouldBlock when it is full, as on a real non-blocking port. Closing one end is a hang-up:
//    the other end still reads what was already sent, then sees kClosed.
//  - MemoryDatagramPair: two connected MemoryDatagram ends (a UDP link). Each direction is a
//    bounded queue of fixed-size slots claimed at construction. As with UDP, a datagram sent into
//    a full queue is lost (send() still reports kOk) and counted; one larger than a slot is
//    refused (kError, like EMSGSIZE).
//
// Nothing allocates after construction. Each ring is single-producer single-consumer with atomic
// indices, so the two ends may be driven from two threads (one thread per end); a single-threaded
// lockstep SITL is deterministic by construction. reopen() must not race with either end.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/exec/io.hpp"

namespace gatsbi::sim {

// Bounded SPSC byte ring. Indices count bytes ever written / read (they never wrap in practice:
// 2^64 bytes).
class ByteRing {
 public:
  explicit ByteRing(std::size_t capacity_bytes);
  std::size_t push(std::span<const std::uint8_t> in);  // producer: copies what fits
  std::size_t pop(std::span<std::uint8_t> out);        // consumer: copies what is there
  std::size_t size() const;
  std::size_t capacity() const { return capacity_; }
  void clear();  // only while neither side is active

 private:
  std::size_t capacity_;
  std::unique_ptr<std::uint8_t[]> bytes_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> read_{0};
};

struct PipeCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  std::uint64_t read_would_block = 0;
  std::uint64_t write_would_block = 0;  // the ring to the peer was full: nothing written
  std::uint64_t partial_writes = 0;     // only part of a write fitted
  std::uint64_t closed_calls = 0;       // calls answered kClosed
};

class PipeByteStream final : public exec::ByteStream {
 public:
  PipeByteStream(ByteRing& inbox, ByteRing& outbox, std::atomic<bool>& own_closed,
                 std::atomic<bool>& peer_closed)
      : inbox_(inbox), outbox_(outbox), own_closed_(own_closed), peer_closed_(peer_closed) {}
  exec::IoResult read(std::span<std::uint8_t> out) override;
  exec::IoResult write(std::span<const std::uint8_t> in) override;
  void close();  // hang up this end
  bool isOpen() const;  // false once either end closed
  std::size_t readable() const { return inbox_.size(); }
  std::size_t writable() const { return outbox_.capacity() - outbox_.size(); }
  const PipeCounters& counters() const { return counters_; }

 private:
  ByteRing& inbox_;
  ByteRing& outbox_;
  std::atomic<bool>& own_closed_;
  std::atomic<bool>& peer_closed_;
  PipeCounters counters_{};
};

class PipeByteStreamPair {
 public:
  // Each direction holds capacity_bytes (a UART driver buffer is typically 4 KiB).
  explicit PipeByteStreamPair(std::size_t capacity_bytes = 4096);
  PipeByteStreamPair(const PipeByteStreamPair&) = delete;
  PipeByteStreamPair& operator=(const PipeByteStreamPair&) = delete;
  PipeByteStream& a() { return a_; }
  PipeByteStream& b() { return b_; }
  // Both ends open again with empty rings (a replugged cable). Counters are kept.
  void reopen();

 private:
  ByteRing a_to_b_;
  ByteRing b_to_a_;
  std::atomic<bool> a_closed_{false};
  std::atomic<bool> b_closed_{false};
  PipeByteStream a_;
  PipeByteStream b_;
};

// Bounded SPSC queue of datagrams in fixed-size slots.
class DatagramRing {
 public:
  DatagramRing(std::size_t slots, std::size_t slot_bytes);
  bool push(std::span<const std::uint8_t> in);  // producer: false when full (in must fit a slot)
  // Consumer: copies the oldest datagram (truncated to out.size()); returns false when empty.
  // length_bytes receives its full length.
  bool pop(std::span<std::uint8_t> out, std::size_t& length_bytes);
  std::size_t size() const;
  std::size_t slots() const { return slots_; }
  std::size_t slotBytes() const { return slot_bytes_; }
  void clear();  // only while neither side is active

 private:
  std::size_t slots_;
  std::size_t slot_bytes_;
  std::unique_ptr<std::uint8_t[]> bytes_;
  std::unique_ptr<std::uint32_t[]> lengths_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> read_{0};
};

struct MemoryDatagramCounters {
  std::uint64_t sent = 0;               // handed to the link (including the lost ones below)
  std::uint64_t lost_peer_full = 0;     // sent into the peer's full queue: lost, as on UDP
  std::uint64_t oversize = 0;           // larger than a slot: refused with kError
  std::uint64_t received = 0;
  std::uint64_t short_reads = 0;        // receive buffer smaller than the datagram: truncated
  std::uint64_t receive_would_block = 0;
  std::uint64_t closed_calls = 0;
};

class MemoryDatagram final : public exec::Datagram {
 public:
  MemoryDatagram(DatagramRing& inbox, DatagramRing& outbox, std::atomic<bool>& closed)
      : inbox_(inbox), outbox_(outbox), closed_(closed) {}
  exec::IoResult receive(std::span<std::uint8_t> out) override;
  exec::IoResult send(std::span<const std::uint8_t> in) override;
  std::size_t queued() const { return inbox_.size(); }
  const MemoryDatagramCounters& counters() const { return counters_; }

 private:
  DatagramRing& inbox_;
  DatagramRing& outbox_;
  std::atomic<bool>& closed_;
  MemoryDatagramCounters counters_{};
};

class MemoryDatagramPair {
 public:
  // Each direction queues up to `slots` datagrams of at most slot_bytes (defaults: one VLP-16
  // data packet per slot, 256 slots ≈ 170 ms of dual-return data).
  explicit MemoryDatagramPair(std::size_t slots = 256, std::size_t slot_bytes = 1248);
  MemoryDatagramPair(const MemoryDatagramPair&) = delete;
  MemoryDatagramPair& operator=(const MemoryDatagramPair&) = delete;
  MemoryDatagram& a() { return a_; }
  MemoryDatagram& b() { return b_; }
  // Both ends answer kClosed from now on (a link taken down); reopen() brings them back empty.
  void close() { closed_.store(true, std::memory_order_release); }
  void reopen();

 private:
  DatagramRing a_to_b_;
  DatagramRing b_to_a_;
  std::atomic<bool> closed_{false};
  MemoryDatagram a_;
  MemoryDatagram b_;
};

}  // namespace gatsbi::sim
