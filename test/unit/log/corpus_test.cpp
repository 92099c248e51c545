// The committed seed corpus of the flight-log fuzzer (test/fuzz/log/corpus/, written by
// test/fuzz/log/make_seeds.cpp) still is what its file names say, so the seeds keep reaching the
// branches they were made for.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/log/flight_log.hpp"

namespace gatsbi::log {
namespace {

std::vector<std::uint8_t> seed(const std::string& name) {
  std::ifstream in(std::string(GATSBI_SOURCE_DIR) + "/test/fuzz/log/corpus/" + name, std::ios::binary);
  EXPECT_TRUE(in) << name;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

ReaderStats readThrough(const std::vector<std::uint8_t>& bytes) {
  FlightLogReader r(bytes);
  EXPECT_TRUE(r.ok());
  while (r.next().event != ReadEvent::kEnd) {
  }
  return r.stats();
}

TEST(LogSeedCorpus, EachSeedIsWhatItsNameSays) {
  const ReaderStats clean = readThrough(seed("clean.log"));
  EXPECT_EQ(clean.records, 6u);
  EXPECT_EQ(clean.corrupt_regions + clean.torn_tails, 0u);

  const ReaderStats header = readThrough(seed("header_only.log"));
  EXPECT_EQ(header.records, 0u);
  EXPECT_FALSE(header.tail_torn);

  const ReaderStats torn = readThrough(seed("torn_tail.log"));
  EXPECT_EQ(torn.records, 5u);
  EXPECT_TRUE(torn.tail_torn);

  const ReaderStats crc = readThrough(seed("crc_middle.log"));
  EXPECT_EQ(crc.records, 5u);
  EXPECT_EQ(crc.corrupt_regions, 1u);

  const ReaderStats zero = readThrough(seed("zero_tail.log"));
  EXPECT_EQ(zero.records, 6u);
  EXPECT_TRUE(zero.tail_torn);

  const ReaderStats two = readThrough(seed("two_segments.log"));
  EXPECT_EQ(two.records, 11u);
  EXPECT_EQ(two.segments, 2u);
  EXPECT_EQ(two.torn_tails, 1u);
  EXPECT_EQ(two.corrupt_regions, 0u);

  FlightLogReader v(seed("bad_version.log"));
  EXPECT_EQ(v.header().status, HeaderStatus::kUnsupportedVersion);
}

}  // namespace
}  // namespace gatsbi::log
