#include "core/exec/errors.hpp"

#include <gtest/gtest.h>

namespace gatsbi::exec {
namespace {

TEST(ErrorRegistry, CountsPerCodeAndKeepsTheLastPlace) {
  ErrorRegistry r;
  r.record(ErrorCode::kLidarMalformed, "a.cpp:1", 10);
  r.record(ErrorCode::kLidarMalformed, GATSBI_HERE, 20);
  r.record(ErrorCode::kLinkLost, "b.cpp:2", 30);
  EXPECT_EQ(r.entry(ErrorCode::kLidarMalformed).count, 2u);
  EXPECT_NE(r.entry(ErrorCode::kLidarMalformed).last_place.find("errors_test.cpp:"), std::string_view::npos);
  EXPECT_EQ(r.entry(ErrorCode::kLidarMalformed).last_time_us, 20);
  EXPECT_EQ(r.entry(ErrorCode::kLinkLost).count, 1u);
  EXPECT_EQ(r.total(), 3u);
  // A code outside the table lands in 'internal' rather than past the array.
  r.record(static_cast<ErrorCode>(999), "c.cpp:3");
  EXPECT_EQ(r.entry(ErrorCode::kInternal).count, 1u);
  EXPECT_EQ(toString(ErrorCode::kArenaExhausted), "arena_exhausted");
  r.clear();
  EXPECT_EQ(r.total(), 0u);
}

}  // namespace
}  // namespace gatsbi::exec
