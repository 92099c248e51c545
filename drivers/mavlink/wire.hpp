#pragma once
// Little-endian field readers and writers for MAVLink payloads. One field list per message drives
// both directions (see messages.cpp), so encode and decode cannot disagree on the wire order.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

namespace gatsbi::mavlink::wire {

template <class T>
concept Scalar = std::is_integral_v<T> || std::is_same_v<T, float> || std::is_same_v<T, double>;

template <class T>
constexpr auto toBits(T v) {
  if constexpr (std::is_same_v<T, float>) {
    return std::bit_cast<std::uint32_t>(v);
  } else if constexpr (std::is_same_v<T, double>) {
    return std::bit_cast<std::uint64_t>(v);
  } else {
    return static_cast<std::make_unsigned_t<T>>(v);
  }
}

// Writes fields in order; reports overflow instead of writing past the end.
class Writer {
 public:
  explicit Writer(std::span<std::uint8_t> out) : out_(out) {}

  template <Scalar T>
  void operator()(const T& v) {
    auto bits = toBits(v);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      put(static_cast<std::uint8_t>(bits & 0xFF));
      if constexpr (sizeof(T) > 1) bits = static_cast<decltype(bits)>(bits >> 8);
    }
  }
  template <class T, std::size_t N>
  void operator()(const std::array<T, N>& a) {
    for (const T& v : a) (*this)(v);
  }

  std::size_t size() const { return pos_; }
  bool overflowed() const { return overflow_; }

 private:
  void put(std::uint8_t b) {
    if (pos_ < out_.size()) {
      out_[pos_++] = b;
    } else {
      overflow_ = true;
    }
  }
  std::span<std::uint8_t> out_;
  std::size_t pos_ = 0;
  bool overflow_ = false;
};

// Reads fields in order; bytes past the end of the payload read as zero, which is exactly the
// MAVLink 2 rule for zero-trimmed payloads and for extension fields an older sender did not send.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> in) : in_(in) {}

  template <Scalar T>
  void operator()(T& v) {
    using Bits = decltype(toBits(T{}));
    Bits bits = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bits = static_cast<Bits>(bits | (static_cast<Bits>(get()) << (8 * i)));
    }
    if constexpr (std::is_same_v<T, float> || std::is_same_v<T, double>) {
      v = std::bit_cast<T>(bits);
    } else {
      v = static_cast<T>(bits);
    }
  }
  template <class T, std::size_t N>
  void operator()(std::array<T, N>& a) {
    for (T& v : a) (*this)(v);
  }

  std::size_t position() const { return pos_; }

 private:
  std::uint8_t get() {
    const std::uint8_t b = pos_ < in_.size() ? in_[pos_] : 0;
    ++pos_;
    return b;
  }
  std::span<const std::uint8_t> in_;
  std::size_t pos_ = 0;
};

}  // namespace gatsbi::mavlink::wire
