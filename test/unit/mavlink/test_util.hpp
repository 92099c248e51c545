#pragma once
// Helpers shared by the MAVLink tests (tests may allocate; the code under test does not).
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "drivers/mavlink/parser.hpp"

namespace gatsbi::mavlink::test {

struct Recorded {
  std::vector<Frame> frames;
  std::vector<std::pair<RejectReason, std::uint32_t>> rejects;
};

class RecordingSink final : public FrameSink {
 public:
  void onFrame(const Frame& frame) override { out.frames.push_back(frame); }
  void onReject(RejectReason reason, std::uint32_t msgid) override { out.rejects.emplace_back(reason, msgid); }
  Recorded out;
};

inline std::vector<std::uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::vector<std::uint8_t> concat(std::initializer_list<std::vector<std::uint8_t>> parts) {
  std::vector<std::uint8_t> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// The integer value of "key": N in a small JSON text, or -1 when absent (the expected files are
// flat and written by a script, so a scan is enough).
inline long long jsonInt(const std::string& text, const std::string& key, std::size_t from = 0) {
  const std::string needle = "\"" + key + "\"";
  std::size_t at = text.find(needle, from);
  if (at == std::string::npos) return -1;
  at = text.find(':', at + needle.size());
  if (at == std::string::npos) return -1;
  ++at;
  while (at < text.size() && (text[at] == ' ' || text[at] == '\n')) ++at;
  if (at >= text.size() || text[at] < '0' || text[at] > '9') return -1;
  return std::stoll(text.substr(at));
}

// The {"id": count} object under "frames_by_msgid".
inline std::map<std::uint32_t, std::uint64_t> jsonCounts(const std::string& text) {
  std::map<std::uint32_t, std::uint64_t> out;
  std::size_t at = text.find("\"frames_by_msgid\"");
  if (at == std::string::npos) return out;
  at = text.find('{', at);
  const std::size_t end = text.find('}', at);
  while (true) {
    const std::size_t q = text.find('"', at);
    if (q == std::string::npos || q > end) break;
    const std::size_t q2 = text.find('"', q + 1);
    const auto id = static_cast<std::uint32_t>(std::stoul(text.substr(q + 1, q2 - q - 1)));
    const std::size_t colon = text.find(':', q2);
    out[id] = std::stoull(text.substr(colon + 1));
    at = colon + 1;
  }
  return out;
}

}  // namespace gatsbi::mavlink::test

#include "drivers/mavlink/crc.hpp"

namespace gatsbi::mavlink::test {

// A v2 frame built by hand (no trimming, any flags), for cases the encoder refuses to make.
inline std::vector<std::uint8_t> rawV2Frame(std::uint32_t msgid, std::uint8_t crc_extra,
                                            const std::vector<std::uint8_t>& payload, std::uint8_t incompat = 0,
                                            std::uint8_t seq = 0, std::uint8_t sysid = 1, std::uint8_t compid = 1) {
  std::vector<std::uint8_t> f;
  f.reserve(kMaxFrameLen);
  for (std::uint8_t b : {std::uint8_t{0xFD}, static_cast<std::uint8_t>(payload.size()), incompat, std::uint8_t{0}, seq,
                         sysid, compid, static_cast<std::uint8_t>(msgid), static_cast<std::uint8_t>(msgid >> 8),
                         static_cast<std::uint8_t>(msgid >> 16)}) {
    f.push_back(b);
  }
  for (std::uint8_t b : payload) f.push_back(b);
  std::uint16_t crc = crcX25(std::span<const std::uint8_t>(f.data() + 1, f.size() - 1));
  crc = crcAccumulate(crc, crc_extra);
  f.push_back(static_cast<std::uint8_t>(crc));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  if (incompat & 0x01) f.insert(f.end(), 13, 0);  // a signature block (not a valid one)
  return f;
}

}  // namespace gatsbi::mavlink::test
