#pragma once
// Bounded little-endian encoding into and decoding from byte spans. Neither side ever reads or
// writes outside its span: a write that does not fit, or a read past the end, sets a sticky
// failure flag and does nothing, so a codec can run a whole field list and check ok() once.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>

namespace gatsbi::log {

class ByteWriter {
 public:
  explicit ByteWriter(std::span<std::uint8_t> out) : out_(out) {}

  template <class T>
    requires std::is_integral_v<T>
  void putInt(T value) {
    using U = std::make_unsigned_t<T>;
    if (!reserve(sizeof(T))) return;
    auto u = static_cast<U>(value);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      out_[used_++] = static_cast<std::uint8_t>(u & 0xFFu);
      if constexpr (sizeof(T) > 1) u = static_cast<U>(u >> 8);
    }
  }
  void putF64(double value) { putInt(std::bit_cast<std::uint64_t>(value)); }
  void putBytes(std::span<const std::uint8_t> bytes) {
    if (!reserve(bytes.size())) return;
    if (!bytes.empty()) std::memcpy(out_.data() + used_, bytes.data(), bytes.size());
    used_ += bytes.size();
  }
  void putChars(std::string_view text) {
    putBytes({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  }

  bool ok() const { return ok_; }
  std::size_t size() const { return used_; }
  void fail() { ok_ = false; }

 private:
  bool reserve(std::size_t n) {
    if (!ok_ || out_.size() - used_ < n) {
      ok_ = false;
      return false;
    }
    return true;
  }

  std::span<std::uint8_t> out_;
  std::size_t used_ = 0;
  bool ok_ = true;
};

class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> in) : in_(in) {}

  template <class T>
    requires std::is_integral_v<T>
  T getInt() {
    using U = std::make_unsigned_t<T>;
    if (!available(sizeof(T))) return T{};
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | (static_cast<U>(in_[used_ + i]) << (8 * i)));
    used_ += sizeof(T);
    return static_cast<T>(u);
  }
  double getF64() { return std::bit_cast<double>(getInt<std::uint64_t>()); }
  std::span<const std::uint8_t> getBytes(std::size_t n) {
    if (!available(n)) return {};
    auto s = in_.subspan(used_, n);
    used_ += n;
    return s;
  }
  std::string_view getChars(std::size_t n) {
    auto s = getBytes(n);
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }

  bool ok() const { return ok_; }
  std::size_t consumed() const { return used_; }
  std::size_t remaining() const { return in_.size() - used_; }

 private:
  bool available(std::size_t n) {
    if (!ok_ || in_.size() - used_ < n) {
      ok_ = false;
      return false;
    }
    return true;
  }

  std::span<const std::uint8_t> in_;
  std::size_t used_ = 0;
  bool ok_ = true;
};

// Reads a little-endian integer at a known-valid position (the caller has checked the length).
template <class T>
  requires std::is_integral_v<T>
T loadLe(const std::uint8_t* p) {
  using U = std::make_unsigned_t<T>;
  U u = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | (static_cast<U>(p[i]) << (8 * i)));
  return static_cast<T>(u);
}

template <class T>
  requires std::is_integral_v<T>
void storeLe(std::uint8_t* p, T value) {
  auto u = static_cast<std::make_unsigned_t<T>>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    p[i] = static_cast<std::uint8_t>(u & 0xFFu);
    if constexpr (sizeof(T) > 1) u = static_cast<decltype(u)>(u >> 8);
  }
}

}  // namespace gatsbi::log
