// docs/parameters.md is generated; this test fails when the committed file and the schema differ.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "core/config/config.hpp"
#include "core/config/schedule.hpp"
#include "core/config/schema.hpp"

namespace gatsbi::config {
namespace {

TEST(ParameterDoc, CommittedFileIsUpToDate) {
  const std::string path = std::string(GATSBI_SOURCE_DIR) + "/docs/parameters.md";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << "missing " << path;
  std::stringstream committed;
  committed << in.rdbuf();
  EXPECT_TRUE(committed.str() == renderParameterDoc())
      << "docs/parameters.md is out of date with the schema in core/config/. Regenerate it:\n"
         "  build/host/tools/gatsbi-paramdoc > docs/parameters.md";
}

TEST(ParameterDoc, ListsEveryKeyRuleAndTaskField) {
  const std::string doc = renderParameterDoc();
  for (const auto& s : parameterSchema()) {
    EXPECT_NE(doc.find("| `" + std::string(s.key) + "` |"), std::string::npos) << s.key;
  }
  for (const Section& s : parameterSections()) {
    EXPECT_NE(doc.find("### `[" + std::string(s.name) + "]`"), std::string::npos) << s.name;
  }
  for (const CrossCheck& c : crossChecks()) {
    EXPECT_NE(doc.find(std::string(c.why)), std::string::npos) << c.key;
  }
  for (const auto& s : taskSchema()) {
    EXPECT_NE(doc.find("| `" + std::string(s.key) + "` |"), std::string::npos) << s.key;
  }
  EXPECT_EQ(doc.find('\r'), std::string::npos);
  ASSERT_FALSE(doc.empty());
  EXPECT_EQ(doc.back(), '\n');
}

}  // namespace
}  // namespace gatsbi::config
