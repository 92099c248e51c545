#include "drivers/sim/memory_transport.hpp"

#include <algorithm>
#include <cstring>

namespace gatsbi::sim {

// ---- ByteRing ----

ByteRing::ByteRing(std::size_t capacity_bytes)
    : capacity_(capacity_bytes > 0 ? capacity_bytes : 1),
      bytes_(new std::uint8_t[capacity_]) {}

std::size_t ByteRing::size() const {
  return static_cast<std::size_t>(written_.load(std::memory_order_acquire) -
                                  read_.load(std::memory_order_acquire));
}

std::size_t ByteRing::push(std::span<const std::uint8_t> in) {
  const std::uint64_t w = written_.load(std::memory_order_relaxed);
  const std::uint64_t r = read_.load(std::memory_order_acquire);
  const std::size_t free = capacity_ - static_cast<std::size_t>(w - r);
  const std::size_t n = std::min(free, in.size());
  const std::size_t at = static_cast<std::size_t>(w % capacity_);
  const std::size_t first = std::min(n, capacity_ - at);
  std::memcpy(bytes_.get() + at, in.data(), first);
  std::memcpy(bytes_.get(), in.data() + first, n - first);
  written_.store(w + n, std::memory_order_release);
  return n;
}

std::size_t ByteRing::pop(std::span<std::uint8_t> out) {
  const std::uint64_t r = read_.load(std::memory_order_relaxed);
  const std::uint64_t w = written_.load(std::memory_order_acquire);
  const std::size_t n = std::min(static_cast<std::size_t>(w - r), out.size());
  const std::size_t at = static_cast<std::size_t>(r % capacity_);
  const std::size_t first = std::min(n, capacity_ - at);
  std::memcpy(out.data(), bytes_.get() + at, first);
  std::memcpy(out.data() + first, bytes_.get(), n - first);
  read_.store(r + n, std::memory_order_release);
  return n;
}

void ByteRing::clear() {
  written_.store(0, std::memory_order_relaxed);
  read_.store(0, std::memory_order_relaxed);
}

// ---- PipeByteStream ----

bool PipeByteStream::isOpen() const {
  return !own_closed_.load(std::memory_order_acquire) &&
         !peer_closed_.load(std::memory_order_acquire);
}

void PipeByteStream::close() { own_closed_.store(true, std::memory_order_release); }

exec::IoResult PipeByteStream::read(std::span<std::uint8_t> out) {
  if (own_closed_.load(std::memory_order_acquire)) {
    ++counters_.closed_calls;
    return {exec::IoStatus::kClosed, 0};
  }
  if (out.empty()) return {exec::IoStatus::kOk, 0};
  const std::size_t n = inbox_.pop(out);
  if (n > 0) {
    counters_.bytes_in += n;
    return {exec::IoStatus::kOk, n};
  }
  // What the peer sent before hanging up is still delivered; only then is the stream closed.
  if (peer_closed_.load(std::memory_order_acquire) && inbox_.size() == 0) {
    ++counters_.closed_calls;
    return {exec::IoStatus::kClosed, 0};
  }
  ++counters_.read_would_block;
  return {exec::IoStatus::kWouldBlock, 0};
}

exec::IoResult PipeByteStream::write(std::span<const std::uint8_t> in) {
  if (!isOpen()) {
    ++counters_.closed_calls;
    return {exec::IoStatus::kClosed, 0};
  }
  if (in.empty()) return {exec::IoStatus::kOk, 0};
  const std::size_t n = outbox_.push(in);
  if (n == 0) {
    ++counters_.write_would_block;
    return {exec::IoStatus::kWouldBlock, 0};
  }
  if (n < in.size()) ++counters_.partial_writes;
  counters_.bytes_out += n;
  return {exec::IoStatus::kOk, n};
}

PipeByteStreamPair::PipeByteStreamPair(std::size_t capacity_bytes)
    : a_to_b_(capacity_bytes),
      b_to_a_(capacity_bytes),
      a_(b_to_a_, a_to_b_, a_closed_, b_closed_),
      b_(a_to_b_, b_to_a_, b_closed_, a_closed_) {}

void PipeByteStreamPair::reopen() {
  a_to_b_.clear();
  b_to_a_.clear();
  a_closed_.store(false, std::memory_order_release);
  b_closed_.store(false, std::memory_order_release);
}

// ---- DatagramRing ----

DatagramRing::DatagramRing(std::size_t slots, std::size_t slot_bytes)
    : slots_(slots > 0 ? slots : 1),
      slot_bytes_(slot_bytes > 0 ? slot_bytes : 1),
      bytes_(new std::uint8_t[slots_ * slot_bytes_]),
      lengths_(new std::uint32_t[slots_]) {}

std::size_t DatagramRing::size() const {
  return static_cast<std::size_t>(written_.load(std::memory_order_acquire) -
                                  read_.load(std::memory_order_acquire));
}

bool DatagramRing::push(std::span<const std::uint8_t> in) {
  const std::uint64_t w = written_.load(std::memory_order_relaxed);
  const std::uint64_t r = read_.load(std::memory_order_acquire);
  if (w - r >= slots_ || in.size() > slot_bytes_) return false;
  const std::size_t slot = static_cast<std::size_t>(w % slots_);
  std::memcpy(bytes_.get() + slot * slot_bytes_, in.data(), in.size());
  lengths_[slot] = static_cast<std::uint32_t>(in.size());
  written_.store(w + 1, std::memory_order_release);
  return true;
}

bool DatagramRing::pop(std::span<std::uint8_t> out, std::size_t& length_bytes) {
  const std::uint64_t r = read_.load(std::memory_order_relaxed);
  const std::uint64_t w = written_.load(std::memory_order_acquire);
  if (w == r) return false;
  const std::size_t slot = static_cast<std::size_t>(r % slots_);
  length_bytes = lengths_[slot];
  std::memcpy(out.data(), bytes_.get() + slot * slot_bytes_, std::min(length_bytes, out.size()));
  read_.store(r + 1, std::memory_order_release);
  return true;
}

void DatagramRing::clear() {
  written_.store(0, std::memory_order_relaxed);
  read_.store(0, std::memory_order_relaxed);
}

// ---- MemoryDatagram ----

exec::IoResult MemoryDatagram::receive(std::span<std::uint8_t> out) {
  if (closed_.load(std::memory_order_acquire)) {
    ++counters_.closed_calls;
    return {exec::IoStatus::kClosed, 0};
  }
  std::size_t length = 0;
  if (!inbox_.pop(out, length)) {
    ++counters_.receive_would_block;
    return {exec::IoStatus::kWouldBlock, 0};
  }
  ++counters_.received;
  if (length > out.size()) {
    ++counters_.short_reads;
    return {exec::IoStatus::kOk, out.size()};
  }
  return {exec::IoStatus::kOk, length};
}

exec::IoResult MemoryDatagram::send(std::span<const std::uint8_t> in) {
  if (closed_.load(std::memory_order_acquire)) {
    ++counters_.closed_calls;
    return {exec::IoStatus::kClosed, 0};
  }
  if (in.size() > outbox_.slotBytes()) {
    ++counters_.oversize;
    return {exec::IoStatus::kError, 0};
  }
  ++counters_.sent;
  if (!outbox_.push(in)) ++counters_.lost_peer_full;
  return {exec::IoStatus::kOk, in.size()};
}

MemoryDatagramPair::MemoryDatagramPair(std::size_t slots, std::size_t slot_bytes)
    : a_to_b_(slots, slot_bytes),
      b_to_a_(slots, slot_bytes),
      a_(b_to_a_, a_to_b_, closed_),
      b_(a_to_b_, b_to_a_, closed_) {}

void MemoryDatagramPair::reopen() {
  a_to_b_.clear();
  b_to_a_.clear();
  closed_.store(false, std::memory_order_release);
}

}  // namespace gatsbi::sim
