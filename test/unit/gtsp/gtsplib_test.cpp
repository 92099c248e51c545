#include "core/gtsp/gtsplib.hpp"

#include <gtest/gtest.h>

#include <string>

#include "test/unit/gtsp/test_util.hpp"

namespace gatsbi::gtsp {
namespace {

TEST(GtspLib, EveryLibraryFileParsesWithTheNodeAndSetCountsOfBestKnown) {
  const auto rows = test::readBestKnown();
  ASSERT_EQ(rows.size(), 143u);
  for (const auto& row : rows) {
    const std::string text = test::readText(test::gtsplibDir() + "/" + row.name + ".gtsp");
    ASSERT_FALSE(text.empty()) << row.name;
    GtspLibProblem p;
    ParseError err;
    ASSERT_EQ(parseGtspLib(text, p, &err), Status::kOk) << row.name << " line " << err.line << ": " << err.reason;
    EXPECT_EQ(p.dimension, row.nodes) << row.name;
    EXPECT_EQ(p.set_count, row.sets) << row.name;
    EXPECT_FALSE(p.name.empty()) << row.name;  // NAME may differ from the file name (40kroB200)
  }
}

TEST(GtspLib, HeaderVariantsWrappedListsAndTextAfterEof) {
  const char* text =
      "COMMENT : comes first\n"
      "NAME  tiny\n"
      "TYPE: GTSP   \n"
      "COMMENT : again\n"
      "DIMENSION : 4 \n"
      "GTSP_SETS:2\n"
      "EDGE_WEIGHT_TYPE : EUC_2D\n"
      "NODE_COORD_SECTION\n"
      "1 0 0\n2 3.0 4.0\n3 6e0 8\n4 0 1.4\n"
      "GTSP_SET_SECTION\n"
      "2 3\n 4\n -1 1 1 2\n-1\n"
      "EOF\n"
      "1 [ANB] names that follow EOF\n";
  GtspLibProblem p;
  ParseError err;
  ASSERT_EQ(parseGtspLib(text, p, &err), Status::kOk) << err.reason;
  EXPECT_EQ(p.name, "tiny");
  EXPECT_EQ(p.type, "GTSP");
  EXPECT_EQ(p.set_of[0], 0);
  EXPECT_EQ(p.set_of[2], 1);
  EXPECT_EQ(p.set_of[3], 1);
  EXPECT_EQ(p.cost(0, 1), 5.0);
  EXPECT_EQ(p.cost(1, 2), 5.0);
  EXPECT_EQ(p.cost(0, 3), 1.0);  // 1.4 rounds to 1
}

TEST(GtspLib, DistanceRules) {
  GtspLibProblem p;
  p.dimension = 2;
  p.x = {0.0, 1.0};
  p.y = {0.0, 1.0};
  p.weight_type = EdgeWeightType::kEuc2d;
  EXPECT_EQ(p.cost(0, 1), 1.0);  // sqrt 2 = 1.41 -> 1
  p.weight_type = EdgeWeightType::kCeil2d;
  EXPECT_EQ(p.cost(0, 1), 2.0);
  p.x = {0.0, 30.0};
  p.y = {0.0, 0.0};
  p.weight_type = EdgeWeightType::kAtt;
  EXPECT_EQ(p.cost(0, 1), 10.0);  // sqrt(900 / 10) = 9.49 -> 9 < 9.49 -> 10
  // GEO: 1 degree of latitude at the TSPLIB radius, 111.3 km, is 112 (truncation + 1).
  p.x = {10.0, 11.0};
  p.y = {20.0, 20.0};
  p.weight_type = EdgeWeightType::kGeo;
  EXPECT_EQ(p.cost(0, 1), 112.0);
  // GEO reads 10.30 as 10 degrees 30 minutes: half a degree.
  p.x = {10.0, 10.30};
  EXPECT_EQ(p.cost(0, 1), 56.0);
  // GEOM: decimal degrees, metres.
  p.x = {10.0, 11.0};
  p.weight_type = EdgeWeightType::kGeom;
  EXPECT_EQ(p.cost(0, 1), 111324.0);
}

TEST(GtspLib, EveryExplicitMatrixLayout) {
  // The symmetric 3x3 matrix [[0 1 2] [1 0 3] [2 3 0]] in each layout.
  struct Case {
    const char* format;
    const char* weights;
  } cases[] = {
      {"FULL_MATRIX", "0 1 2\n1 0 3\n2 3 0"},
      {"LOWER_DIAG_ROW", "0\n1 0\n2 3 0"},
      {"UPPER_DIAG_ROW", "0 1 2\n0 3\n0"},
      {"UPPER_ROW", "1 2\n3"},
      {"LOWER_ROW", "1\n2 3"},
  };
  for (const auto& c : cases) {
    const std::string text = std::string("NAME : m\nTYPE : GTSP\nDIMENSION : 3\nGTSP_SETS : 3\nEDGE_WEIGHT_TYPE : EXPLICIT\n") +
                             "EDGE_WEIGHT_FORMAT : " + c.format + "\nEDGE_WEIGHT_SECTION\n" + c.weights +
                             "\nGTSP_SET_SECTION\n1 1 -1\n2 2 -1\n3 3 -1\nEOF\n";
    GtspLibProblem p;
    ParseError err;
    ASSERT_EQ(parseGtspLib(text, p, &err), Status::kOk) << c.format << ": " << err.reason;
    EXPECT_EQ(p.cost(0, 1), 1.0) << c.format;
    EXPECT_EQ(p.cost(1, 0), 1.0) << c.format;
    EXPECT_EQ(p.cost(0, 2), 2.0) << c.format;
    EXPECT_EQ(p.cost(2, 1), 3.0) << c.format;
    EXPECT_EQ(p.cost(1, 2), 3.0) << c.format;
  }
}

TEST(GtspLib, AsymmetricFullMatrixKeepsDirection) {
  const char* text =
      "NAME : a\nTYPE : AGTSP\nDIMENSION : 2\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
      "EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n9999 5\n7 9999\nGTSP_SET_SECTION\n1 1 -1\n2 2 -1\n";
  GtspLibProblem p;
  ASSERT_EQ(parseGtspLib(text, p), Status::kOk);
  EXPECT_EQ(p.cost(0, 1), 5.0);
  EXPECT_EQ(p.cost(1, 0), 7.0);
  Capacity cap;
  cap.max_vertices = 2;
  cap.max_clusters = 2;
  Instance inst(cap);
  ASSERT_EQ(buildInstance(p, inst), Status::kOk);
  EXPECT_EQ(inst.cost(0, 1), 5.0);
  EXPECT_EQ(inst.cost(1, 0), 7.0);
  EXPECT_FALSE(inst.isSymmetric());
  Capacity small;
  small.max_vertices = 1;
  small.max_clusters = 2;
  Instance tiny(small);
  EXPECT_EQ(buildInstance(p, tiny), Status::kCapacityExceeded);
}

TEST(GtspLib, BadInputGivesAReasonAndALine) {
  const std::string head = "NAME : b\nTYPE : GTSP\nDIMENSION : 3\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : EUC_2D\n";
  const std::string coords = "NODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\n";
  const std::string sets = "GTSP_SET_SECTION\n1 1 2 -1\n2 3 -1\nEOF\n";
  const std::string bad[] = {
      "",
      "garbage",
      head + coords,                                                   // no sets
      head + sets,                                                     // no coordinates
      head + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n",                     // truncated
      head + "NODE_COORD_SECTION\n1 0 0\n1 1 1\n3 2 2\n" + sets,       // repeated id
      head + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n4 2 2\n" + sets,       // id out of range
      head + "NODE_COORD_SECTION\n1 0 0\n2 x 1\n3 2 2\n" + sets,       // not a number
      head + coords + "GTSP_SET_SECTION\n1 1 2 -1\n2 2 3 -1\n",        // node in two sets
      head + coords + "GTSP_SET_SECTION\n1 1 2 -1\n3 3 -1\n",          // set id out of range
      head + coords + "GTSP_SET_SECTION\n1 1 2 -1\n2 3\n",             // no -1
      head + coords + "GTSP_SET_SECTION\n1 1 -1\n2 3 -1\n",            // node 2 in no set
      head + coords + "GTSP_SET_SECTION\n1 -1\n2 1 2 3 -1\n",          // empty set
      "DIMENSION : 99999999\n",                                        // too large
      "DIMENSION : -3\n",
      "NAME : x\nDIMENSION : 2\nGTSP_SETS : 1\nEDGE_WEIGHT_TYPE : XRAY1\n",
      "DIMENSION : 2\nGTSP_SETS : 1\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_SECTION\n1 2\n",  // no format
      "DIMENSION : 3\nGTSP_SETS : 1\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\nEDGE_WEIGHT_SECTION\n1 2\n",
      "DIMENSION : 2\nGTSP_SETS : 1\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\nEDGE_WEIGHT_SECTION\n-4\n",
      head + coords + sets + "",  // valid: checked below
      "NODE_COORD_SECTION\n1 0 0\n",
      head + "FROBNICATE : 1\n" + coords + sets,
  };
  for (std::size_t i = 0; i < std::size(bad); ++i) {
    GtspLibProblem p;
    ParseError err;
    const Status s = parseGtspLib(bad[i], p, &err);
    if (i == std::size(bad) - 3) {
      EXPECT_EQ(s, Status::kOk) << err.reason;
      continue;
    }
    EXPECT_EQ(s, Status::kParseError) << "case " << i;
    EXPECT_NE(std::string(err.reason), "") << "case " << i;
    EXPECT_GE(err.line, 1u) << "case " << i;
  }
  // A problem that was never parsed is refused by buildInstance, not indexed out of range.
  GtspLibProblem empty;
  empty.dimension = 5;
  empty.set_count = 2;
  Capacity cap;
  cap.max_vertices = 8;
  cap.max_clusters = 8;
  Instance inst(cap);
  EXPECT_EQ(buildInstance(empty, inst), Status::kParseError);
}

}  // namespace
}  // namespace gatsbi::gtsp
