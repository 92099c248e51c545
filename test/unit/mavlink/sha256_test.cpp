#include <gtest/gtest.h>

#include <string>
#include <string_view>
#include <vector>

#include "drivers/mavlink/sha256.hpp"

namespace gatsbi::mavlink {
namespace {

std::span<const std::uint8_t> bytesOf(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string hex(const Sha256Digest& d) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : d) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

// Test vectors of FIPS 180-4 (NIST "SHA-256 examples") and the long-message vector.
TEST(MavlinkSha256, FipsOneBlock) {
  EXPECT_EQ(hex(sha256(bytesOf("abc"))), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(MavlinkSha256, FipsEmpty) {
  EXPECT_EQ(hex(sha256({})), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(MavlinkSha256, FipsTwoBlocks448Bits) {
  EXPECT_EQ(hex(sha256(bytesOf("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"))),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(MavlinkSha256, Fips896Bits) {
  EXPECT_EQ(hex(sha256(bytesOf("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu"))),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

TEST(MavlinkSha256, FipsOneMillionA) {
  const std::vector<std::uint8_t> a(1'000'000, 'a');
  EXPECT_EQ(hex(sha256(a)), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(MavlinkSha256, AnySplitOfTheInputGivesTheSameDigest) {
  std::vector<std::uint8_t> data(300);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 7 + 3);
  const Sha256Digest whole = sha256(data);
  for (std::size_t split : {1u, 55u, 56u, 63u, 64u, 65u, 128u, 299u}) {
    Sha256 h;
    h.update(std::span<const std::uint8_t>(data).first(split));
    h.update(std::span<const std::uint8_t>(data).subspan(split));
    EXPECT_EQ(h.finish(), whole) << "split at " << split;
  }
  // Byte by byte, and finish() leaves the object ready for the next message.
  Sha256 h;
  for (std::uint8_t b : data) h.update(std::span<const std::uint8_t>(&b, 1));
  EXPECT_EQ(h.finish(), whole);
  h.update(bytesOf("abc"));
  EXPECT_EQ(hex(h.finish()), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(MavlinkSha256, PaddingBoundaries) {
  // Lengths around the 55/56-byte padding edge must all differ and be stable.
  std::vector<Sha256Digest> seen;
  for (std::size_t n = 50; n < 70; ++n) {
    const std::vector<std::uint8_t> m(n, 'x');
    const Sha256Digest d = sha256(m);
    for (const auto& s : seen) EXPECT_NE(s, d);
    seen.push_back(d);
  }
  EXPECT_EQ(hex(sha256(std::vector<std::uint8_t>(64, 'a'))),
            "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
}

}  // namespace
}  // namespace gatsbi::mavlink
