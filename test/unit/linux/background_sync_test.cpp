#include "drivers/linux/background_sync.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace gatsbi::linux_io {
namespace {

std::string tempPath() {
  char tmpl[] = "/tmp/gatsbi-bgsync-XXXXXX";
  const int fd = mkstemp(tmpl);
  ::close(fd);
  ::unlink(tmpl);
  return tmpl;
}

TEST(BackgroundSync, AppendsPassThroughAndSyncsOffThread) {
  const std::string path = tempPath();
  FileStorage file;
  ASSERT_EQ(file.open(path.c_str()), exec::IoStatus::kOk);
  {
    BackgroundSync sync(file);
    const std::vector<std::uint8_t> bytes = {1, 2, 3, 4, 5};
    for (int i = 0; i < 50; ++i) {
      ASSERT_EQ(sync.append(bytes).status, exec::IoStatus::kOk);
      EXPECT_EQ(sync.flush(), exec::IoStatus::kOk);
    }
    EXPECT_EQ(sync.syncNow(), exec::IoStatus::kOk);
    const BackgroundSyncCounters c = sync.counters();
    EXPECT_EQ(c.requests, 50u);
    // Every request either started a sync or joined a pending one; the final syncNow() adds one.
    EXPECT_GE(c.syncs, 1u);
    EXPECT_LE(c.syncs, 51u);
    EXPECT_EQ(c.failures, 0u);
  }
  std::ifstream in(path, std::ios::binary);
  const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(got.size(), 250u);
  std::remove(path.c_str());
}

TEST(BackgroundSync, ReportsAClosedFile) {
  FileStorage file;  // never opened
  BackgroundSync sync(file);
  EXPECT_EQ(sync.flush(), exec::IoStatus::kClosed);
  EXPECT_EQ(sync.syncNow(), exec::IoStatus::kClosed);
  EXPECT_EQ(sync.counters().failures, 0u);
}

}  // namespace
}  // namespace gatsbi::linux_io
