#pragma once
// The messages this build can CRC-check: id, CRC_EXTRA and full payload length (extensions
// included), from the official common.xml / ardupilotmega.xml definitions. A frame whose id is not
// here cannot be validated and is counted as unknown.
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::mavlink {

struct MessageInfo {
  std::uint32_t msgid;
  std::uint8_t crc_extra;
  std::uint8_t max_payload_len;  // with every extension field; shorter v2 payloads were zero-trimmed
  const char* name;
};

inline constexpr std::size_t kKnownMessageCount = 76;

// Sorted by msgid.
std::span<const MessageInfo, kKnownMessageCount> messageTable();

// Index into messageTable(), or -1 when the id is unknown. Binary search: O(log n), no allocation.
int findMessageIndex(std::uint32_t msgid);

// nullptr when unknown.
const MessageInfo* findMessage(std::uint32_t msgid);

}  // namespace gatsbi::mavlink
