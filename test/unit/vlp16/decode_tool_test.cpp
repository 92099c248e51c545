// `gatsbi-decode vlp16 FILE` reproduces the reference decodes byte for byte and fails cleanly.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

RunResult runDecode(const std::string& file) {
  static int counter = 0;
  const std::string base = ::testing::TempDir() + "vlp16_decode_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::string command = std::string("'") + GATSBI_DECODE_TOOL + "' vlp16 '" + file + "' > '" + base + ".out' 2> '" + base + ".err'";
  const int status = std::system(command.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = test::readText(base + ".out");
  r.err = test::readText(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

std::string writeTemp(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = ::testing::TempDir() + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

TEST(Vlp16DecodeTool, EinridePacketIsIdenticalToTheReference) {
  const RunResult r = runDecode(test::lidarPath("einride_vlp16-go_packet.bin"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::string expected = test::readText(test::lidarPath("expected/einride_vlp16-go_packet.ref_all_returns.csv"));
  ASSERT_FALSE(expected.empty());
  EXPECT_TRUE(r.out == expected) << "output differs from the reference";
}

TEST(Vlp16DecodeTool, RustPcapIsIdenticalToTheReference) {
  const RunResult r = runDecode(test::lidarPath("rust-lidar-utils_velodyne_example_2019.pcap"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string expected =
      test::readText(test::lidarPath("expected/rust-lidar-utils_velodyne_example_2019.ref_all_returns.csv.gz"));
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(r.out.size(), expected.size());
  EXPECT_TRUE(r.out == expected) << "output differs from the reference";
}

TEST(Vlp16DecodeTool, DualReturnPcapAndRawDumpGiveTheSameRows) {
  const RunResult pcap = runDecode(test::lidarPath("nebula_vlp16_1673400471837873222.pcap"));
  const RunResult raw = runDecode(test::lidarPath("nebula_vlp16_1673400471837873222.bin"));
  EXPECT_EQ(pcap.exit_code, 0) << pcap.err;
  EXPECT_EQ(raw.exit_code, 0) << raw.err;
  EXPECT_TRUE(pcap.out == raw.out);
  EXPECT_EQ(std::count(pcap.out.begin(), pcap.out.end(), '\n'), 1 + 603 * 384);
}

TEST(Vlp16DecodeTool, BadFilesExitTwoWithOneLine) {
  const auto pcap = test::readFile(test::lidarPath("rust-lidar-utils_velodyne_example_2019.pcap"));
  const auto raw = test::readFile(test::lidarPath("einride_vlp16-go_packet.bin"));
  std::vector<std::uint8_t> not_vlp16 = raw;
  not_vlp16[1205] = 0x28;  // a VLP-32C packet
  const std::vector<std::string> bad = {
      writeTemp("truncated.pcap", std::vector<std::uint8_t>(pcap.begin(), pcap.begin() + 5000)),
      writeTemp("short.bin", std::vector<std::uint8_t>(raw.begin(), raw.begin() + 1000)),
      writeTemp("empty.bin", {}),
      writeTemp("vlp32.bin", not_vlp16),
      ::testing::TempDir() + "does_not_exist.pcap",
  };
  for (const std::string& path : bad) {
    const RunResult r = runDecode(path);
    EXPECT_EQ(r.exit_code, 2) << path;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("gatsbi-decode vlp16: ", 0), 0u) << r.err;
    std::remove(path.c_str());
  }
}

}  // namespace
}  // namespace gatsbi::vlp16
