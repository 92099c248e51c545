// gatsbi-decode mavlink FILE [--tlog] [--key KEYFILE [--require-signed]]
// Scans a raw MAVLink byte stream or a .tlog with the flight parser and prints one JSON object of
// counts on stdout. With --key, signed frames are also verified with the flight verifier.
#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "drivers/mavlink/message_table.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/mavlink/signing.hpp"
#include "tools/decode/commands.hpp"

namespace gatsbi::tools {
namespace {

namespace mav = gatsbi::mavlink;

constexpr std::size_t kReadChunk = 64 * 1024;
constexpr std::size_t kMaxKeyFileLen = 256;

void usage() {
  std::fprintf(stderr,
               "usage: gatsbi-decode mavlink FILE [--tlog] [--key KEYFILE [--require-signed]]\n"
               "  --tlog            FILE is a .tlog: each frame follows an 8-byte big-endian µs timestamp\n"
               "  --key KEYFILE     verify MAVLink 2 signatures (32 raw bytes or 64 hex; mode 0600)\n"
               "  --require-signed  with --key: count unsigned frames as rejected\n");
}

class Counter final : public mav::FrameSink {
 public:
  explicit Counter(mav::SignatureVerifier* verifier) : verifier_(verifier) {}
  void onFrame(const mav::Frame& frame) override {
    if (verifier_ != nullptr) verifier_->check(frame);
  }

 private:
  mav::SignatureVerifier* verifier_;
};

bool loadKey(const char* path, mav::SigningKey& key) {
  struct stat st {};
  if (::stat(path, &st) != 0) {
    std::fprintf(stderr, "gatsbi-decode mavlink: cannot stat key file %s: %s\n", path, std::strerror(errno));
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    std::fprintf(stderr, "gatsbi-decode mavlink: key file %s is not a regular file\n", path);
    return false;
  }
  const mav::KeyFileModeError mode = mav::checkKeyFileMode(static_cast<std::uint32_t>(st.st_mode));
  if (mode != mav::KeyFileModeError::kOk) {
    std::fprintf(stderr, "gatsbi-decode mavlink: %s: %s\n", path, mav::describe(mode));
    return false;
  }
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    std::fprintf(stderr, "gatsbi-decode mavlink: cannot open key file %s: %s\n", path, std::strerror(errno));
    return false;
  }
  std::array<std::uint8_t, kMaxKeyFileLen + 1> bytes{};
  const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  const mav::KeyError err = mav::parseSigningKey(std::span<const std::uint8_t>(bytes.data(), n), key);
  if (err != mav::KeyError::kOk) {
    std::fprintf(stderr, "gatsbi-decode mavlink: %s: %s\n", path, mav::describe(err));
    return false;
  }
  return true;
}

void printJson(const mav::ParserStats& s, std::uint64_t bytes, const mav::SignatureVerifier* verifier) {
  std::string out = "{\"frames_by_msgid\": {";
  bool first = true;
  const auto table = mav::messageTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (s.accepted_by_index[i] == 0) continue;
    out += first ? "" : ", ";
    first = false;
    out += "\"" + std::to_string(table[i].msgid) + "\": " + std::to_string(s.accepted_by_index[i]);
  }
  out += "}";
  const auto field = [&out](const char* name, std::uint64_t v) {
    out += ", \"";
    out += name;
    out += "\": " + std::to_string(v);
  };
  field("crc_fail", s.crc_fail);
  field("unknown_msgid", s.unknown_msgid);
  field("resync_bytes", s.resync_bytes);
  field("v1", s.v1);
  field("v2", s.v2);
  field("signed", s.signed_frames);
  field("bad_incompat", s.bad_incompat);
  field("truncated", s.truncated);
  field("zero_trimmed", s.zero_trimmed);
  field("bytes", bytes);
  if (verifier != nullptr) {
    const mav::SigningStats& v = verifier->stats();
    out += ", \"signature\": {\"accepted\": " + std::to_string(v.accepted) +
           ", \"accepted_unsigned\": " + std::to_string(v.accepted_unsigned) +
           ", \"rejected_unsigned\": " + std::to_string(v.rejected_unsigned) +
           ", \"bad_signature\": " + std::to_string(v.bad_signature) + ", \"replay\": " + std::to_string(v.replay) +
           ", \"stale\": " + std::to_string(v.stale) +
           ", \"stream_table_full\": " + std::to_string(v.stream_table_full) + "}";
  }
  out += "}\n";
  std::fputs(out.c_str(), stdout);
}

}  // namespace

int decodeMavlinkMain(int argc, char** argv) {
  const char* path = nullptr;
  const char* key_path = nullptr;
  bool tlog = false;
  bool require_signed = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--tlog") == 0) {
      tlog = true;
    } else if (std::strcmp(argv[i], "--require-signed") == 0) {
      require_signed = true;
    } else if (std::strcmp(argv[i], "--key") == 0 && i + 1 < argc) {
      key_path = argv[++i];
    } else if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      usage();
      return 0;
    } else if (argv[i][0] == '-' || path != nullptr) {
      std::fprintf(stderr, "gatsbi-decode mavlink: unexpected argument '%s'\n", argv[i]);
      usage();
      return 2;
    } else {
      path = argv[i];
    }
  }
  if (path == nullptr || (require_signed && key_path == nullptr)) {
    usage();
    return 2;
  }

  std::optional<mav::SignatureVerifier> verifier;
  if (key_path != nullptr) {
    mav::SigningKey key{};
    if (!loadKey(key_path, key)) return 1;
    mav::VerifierConfig config{};
    config.require_signed = require_signed;
    verifier.emplace(key, config);
  }

  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    std::fprintf(stderr, "gatsbi-decode mavlink: cannot open %s: %s\n", path, std::strerror(errno));
    return 1;
  }
  mav::Parser parser(tlog ? mav::StreamFormat::kTlog : mav::StreamFormat::kRaw);
  Counter sink(verifier ? &*verifier : nullptr);
  static std::array<std::uint8_t, kReadChunk> chunk{};
  std::uint64_t total = 0;
  for (;;) {
    const std::size_t n = std::fread(chunk.data(), 1, chunk.size(), f);
    if (n > 0) {
      parser.feed(std::span<const std::uint8_t>(chunk.data(), n), sink);
      total += n;
    }
    if (n < chunk.size()) break;
  }
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) {
    std::fprintf(stderr, "gatsbi-decode mavlink: read error on %s\n", path);
    return 1;
  }
  parser.endOfStream(sink);
  printJson(parser.stats(), total, verifier ? &*verifier : nullptr);
  return 0;
}

}  // namespace gatsbi::tools
