#include "core/gtsp/instance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace gatsbi::gtsp {
namespace {

Capacity cap(int n, int m) {
  Capacity c;
  c.max_vertices = n;
  c.max_clusters = m;
  return c;
}

TEST(GtspInstance, EuclideanCostsFromPointsAndEdgeOverrides) {
  Instance inst(cap(8, 4));
  VertexId a = kNoVertex, b = kNoVertex;
  ASSERT_EQ(inst.addVertex(0, Point3{0, 0, 0}, &a), Status::kOk);
  ASSERT_EQ(inst.addVertex(1, Point3{1, 2, 2}, &b), Status::kOk);
  EXPECT_DOUBLE_EQ(inst.cost(a, b), 3.0);
  EXPECT_DOUBLE_EQ(inst.cost(b, a), 3.0);
  EXPECT_TRUE(inst.isSymmetric());
  // Lazy evaluation: one directed edge gets its RRT* length; the instance becomes asymmetric.
  ASSERT_EQ(inst.setCost(a, b, 4.5), Status::kOk);
  EXPECT_DOUBLE_EQ(inst.cost(a, b), 4.5);
  EXPECT_DOUBLE_EQ(inst.cost(b, a), 3.0);
  EXPECT_FALSE(inst.isSymmetric());
  EXPECT_EQ(inst.setCost(a, b, -1.0), Status::kInvalidCost);
  EXPECT_EQ(inst.setCost(a, b, std::nan("")), Status::kInvalidCost);
  EXPECT_EQ(inst.setCost(a, 7, 1.0), Status::kInvalidVertex);
  EXPECT_EQ(inst.clusterCount(), 2);
}

TEST(GtspInstance, SymmetryCountMatchesAFullScan) {
  // isSymmetric() is O(1) from a count that setCost() keeps; it must agree with a scan after
  // any sequence of edits, including ones that restore symmetry, and reset() clears it.
  Instance inst(cap(12, 4));
  for (int round = 0; round < 2; ++round) {
    inst.reset();
    for (int v = 0; v < 10; ++v) ASSERT_EQ(inst.addVertex(v % 3, Point3{double(v), double(v * v % 7), 0}), Status::kOk);
    EXPECT_TRUE(inst.isSymmetric());
    std::uint32_t x = 12345u + static_cast<std::uint32_t>(round);
    for (int step = 0; step < 400; ++step) {
      x = x * 1664525u + 1013904223u;
      const VertexId a = static_cast<VertexId>((x >> 8) % 10), b = static_cast<VertexId>((x >> 16) % 10);
      const Cost c = (x >> 28) < 2 ? kInfiniteCost : static_cast<double>((x >> 24) % 4);
      ASSERT_EQ(inst.setCost(a, b, c), Status::kOk);
      ASSERT_EQ(inst.isSymmetric(), inst.isSymmetricSlow()) << step;
    }
    for (VertexId a = 0; a < 10; ++a) {
      for (VertexId b = 0; b < a; ++b) ASSERT_EQ(inst.setSymmetricCost(a, b, 1.0), Status::kOk);
    }
    EXPECT_TRUE(inst.isSymmetric());
    ASSERT_EQ(inst.addStartVertex(Point3{1, 1, 1}), Status::kOk);
    EXPECT_TRUE(inst.isSymmetric());
    ASSERT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
    EXPECT_FALSE(inst.isSymmetric());
    EXPECT_EQ(inst.isSymmetric(), inst.isSymmetricSlow());
  }
}

// Every pair without the start mirrored (what an open path from the start keeps), by a scan.
bool symmetricAwayFromStartSlow(const Instance& inst) {
  for (VertexId a = 0; a < inst.vertexCount(); ++a) {
    for (VertexId b = 0; b < a; ++b) {
      if (a != inst.startVertex() && b != inst.startVertex() && inst.cost(a, b) != inst.cost(b, a)) return false;
    }
  }
  return true;
}

TEST(GtspInstance, SymmetryAwayFromTheStartMatchesAScan) {
  // isSymmetricAwayFromStart() (the cover solver reads an insertion's edges from one row when it
  // holds) is O(1) from a second count; it must agree with a scan through an open path, edits of
  // the start's edges and of others, and a start that moves to a vertex with asymmetric edges.
  Instance inst(cap(12, 12));
  for (int v = 0; v < 9; ++v) ASSERT_EQ(inst.addVertex(v % 3, Point3{double(v), double(v * v % 7), 0}), Status::kOk);
  VertexId start = kNoVertex;
  ASSERT_EQ(inst.addStartVertex(Point3{1, 1, 1}, &start), Status::kOk);
  ASSERT_EQ(inst.addVisitCost(2.0), Status::kOk);
  ASSERT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
  EXPECT_FALSE(inst.isSymmetric());
  EXPECT_TRUE(inst.isSymmetricAwayFromStart());
  std::uint32_t x = 777u;
  int away_broken = 0;
  for (int step = 0; step < 600; ++step) {
    x = x * 1664525u + 1013904223u;
    const VertexId a = static_cast<VertexId>((x >> 8) % 10), b = static_cast<VertexId>((x >> 16) % 10);
    const Cost c = (x >> 28) < 2 ? kInfiniteCost : static_cast<double>((x >> 24) % 4);
    if (step % 50 == 49) {
      ASSERT_EQ(inst.setStartVertex(a), Status::kOk);
    } else if ((x >> 4) % 3 == 0) {
      ASSERT_EQ(inst.setSymmetricCost(a, b, c), Status::kOk);
    } else {
      ASSERT_EQ(inst.setCost(a, b, c), Status::kOk);
    }
    ASSERT_EQ(inst.isSymmetricAwayFromStart(), symmetricAwayFromStartSlow(inst)) << step;
    ASSERT_EQ(inst.isSymmetric(), inst.isSymmetricSlow()) << step;
    away_broken += inst.isSymmetricAwayFromStart() ? 0 : 1;
  }
  EXPECT_GT(away_broken, 0);  // the edits did break it at times
  inst.reset(ClusterModel::kCovering);
  EXPECT_TRUE(inst.isSymmetricAwayFromStart());
}

TEST(GtspInstance, StartVertexGetsItsOwnClusterAndOpenPathZeroesReturnEdges) {
  Instance inst(cap(8, 4));
  ASSERT_EQ(inst.addVertex(0, Point3{1, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addVertex(0, Point3{2, 0, 0}), Status::kOk);
  VertexId s = kNoVertex;
  ASSERT_EQ(inst.addStartVertex(Point3{0, 0, 0}, &s), Status::kOk);
  EXPECT_EQ(inst.startVertex(), s);
  EXPECT_EQ(inst.clusterOf(s), 1);
  EXPECT_EQ(inst.clusterSize(1), 1);
  ASSERT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
  EXPECT_DOUBLE_EQ(inst.cost(0, s), 0.0);
  EXPECT_DOUBLE_EQ(inst.cost(s, 1), 2.0);
  // A tour must contain the start vertex.
  const VertexId without_start[] = {0};
  EXPECT_EQ(inst.checkTour(without_start), Status::kInvalidTour);
  const VertexId with_start[] = {s, 1};
  EXPECT_EQ(inst.checkTour(with_start), Status::kOk);
}

TEST(GtspInstance, VisitCostIsPaidOncePerVisitedVertexAndStaysSymmetric) {
  Instance inst(cap(8, 4));
  VertexId a = kNoVertex, b = kNoVertex, s = kNoVertex;
  ASSERT_EQ(inst.addVertex(0, Point3{3, 0, 0}, &a), Status::kOk);
  ASSERT_EQ(inst.addVertex(1, Point3{3, 4, 0}, &b), Status::kOk);
  ASSERT_EQ(inst.addStartVertex(Point3{0, 0, 0}, &s), Status::kOk);
  EXPECT_EQ(inst.addVisitCost(-1.0), Status::kInvalidCost);
  EXPECT_EQ(inst.addVisitCost(std::nan("")), Status::kInvalidCost);
  ASSERT_EQ(inst.addVisitCost(2.0), Status::kOk);
  EXPECT_TRUE(inst.isSymmetric());
  EXPECT_EQ(inst.isSymmetric(), inst.isSymmetricSlow());
  EXPECT_DOUBLE_EQ(inst.cost(a, b), 4.0 + 2.0);  // half at each end
  EXPECT_DOUBLE_EQ(inst.cost(s, a), 3.0 + 1.0);  // the start pays nothing
  EXPECT_DOUBLE_EQ(inst.travelCost(a, b), 4.0);
  EXPECT_DOUBLE_EQ(inst.travelCost(s, a), 3.0);
  // A closed tour s -> a -> b -> s: 3 + 4 + 5 of travel, two visits.
  const VertexId tour[] = {s, a, b};
  EXPECT_DOUBLE_EQ(inst.tourCost(tour), 12.0 + 2 * 2.0);
  ASSERT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
  EXPECT_DOUBLE_EQ(inst.travelCost(b, s), 0.0);
  inst.reset();
  EXPECT_DOUBLE_EQ(inst.visitCost(), 0.0);
}

TEST(GtspInstance, VisitCostKeepsAnAsymmetricInstanceCounted) {
  Instance inst(cap(8, 4));
  VertexId a = kNoVertex, b = kNoVertex, c = kNoVertex;
  ASSERT_EQ(inst.addVertex(0, Point3{0, 0, 0}, &a), Status::kOk);
  ASSERT_EQ(inst.addVertex(1, Point3{3, 0, 0}, &b), Status::kOk);
  ASSERT_EQ(inst.addVertex(2, Point3{3, 4, 0}, &c), Status::kOk);
  ASSERT_EQ(inst.setCost(a, b, 7.0), Status::kOk);  // b -> a stays 3
  ASSERT_FALSE(inst.isSymmetric());
  ASSERT_EQ(inst.addVisitCost(2.0), Status::kOk);
  EXPECT_DOUBLE_EQ(inst.cost(a, b), 9.0);
  EXPECT_DOUBLE_EQ(inst.cost(b, a), 5.0);
  EXPECT_DOUBLE_EQ(inst.cost(b, c), 6.0);
  EXPECT_FALSE(inst.isSymmetric());
  EXPECT_EQ(inst.isSymmetric(), inst.isSymmetricSlow());
  // Made symmetric again by hand, the count follows.
  ASSERT_EQ(inst.setCost(a, b, 5.0), Status::kOk);
  EXPECT_TRUE(inst.isSymmetric());
  EXPECT_EQ(inst.isSymmetric(), inst.isSymmetricSlow());
}

TEST(GtspInstance, CapacityOverflowIsRejected) {
  Instance inst(cap(2, 2));
  EXPECT_EQ(inst.addVertex(0), Status::kOk);
  EXPECT_EQ(inst.addVertex(5), Status::kCapacityExceeded);
  EXPECT_EQ(inst.addVertex(-1), Status::kInvalidCluster);
  EXPECT_EQ(inst.addVertex(1), Status::kOk);
  EXPECT_EQ(inst.addVertex(1), Status::kCapacityExceeded);
  EXPECT_EQ(inst.setClusterCount(3), Status::kCapacityExceeded);
  const ClusterId covers[] = {0, 1};
  EXPECT_EQ(inst.addCoveringVertex(covers), Status::kWrongModel);
}

TEST(GtspInstance, ValidateNamesEmptyAndUnreachableClusters) {
  Instance inst(cap(8, 4));
  EXPECT_EQ(inst.validate(), Status::kNoClusters);
  ASSERT_EQ(inst.setClusterCount(3), Status::kOk);
  ASSERT_EQ(inst.addVertex(0, Point3{0, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addVertex(2, Point3{1, 0, 0}), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kEmptyCluster);
  EXPECT_EQ(inst.problemCluster(), 1);
  ASSERT_EQ(inst.addVertex(1, Point3{2, 0, 0}), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kOk);
  // Nothing can enter cluster 1.
  ASSERT_EQ(inst.setCost(0, 2, kInfiniteCost), Status::kOk);
  ASSERT_EQ(inst.setCost(1, 2, kInfiniteCost), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kUnreachableCluster);
  EXPECT_EQ(inst.problemCluster(), 1);
}

TEST(GtspInstance, ValidateNamesACoveringClusterNothingEntersOrLeaves) {
  Instance inst(cap(4, 4));
  inst.reset(ClusterModel::kCovering);
  const ClusterId c01[] = {0, 1};
  const ClusterId c1[] = {1};
  const ClusterId c2[] = {2};
  ASSERT_EQ(inst.addCoveringVertex(c01, Point3{0, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addCoveringVertex(c1, Point3{1, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addCoveringVertex(c2, Point3{2, 0, 0}), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kOk);
  // Nothing enters vertex 1, but cluster 1 is entered through vertex 0.
  ASSERT_EQ(inst.setCost(0, 1, kInfiniteCost), Status::kOk);
  ASSERT_EQ(inst.setCost(2, 1, kInfiniteCost), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kOk);
  // Nothing enters vertex 2, the only member of cluster 2.
  ASSERT_EQ(inst.setCost(0, 1, 1.0), Status::kOk);
  ASSERT_EQ(inst.setCost(0, 2, kInfiniteCost), Status::kOk);
  ASSERT_EQ(inst.setCost(1, 2, kInfiniteCost), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kUnreachableCluster);
  EXPECT_EQ(inst.problemCluster(), 2);
  // Entered again; then nothing leaves it.
  ASSERT_EQ(inst.setCost(1, 2, 1.0), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kOk);
  ASSERT_EQ(inst.setCost(2, 0, kInfiniteCost), Status::kOk);
  EXPECT_EQ(inst.validate(), Status::kUnreachableCluster);
  EXPECT_EQ(inst.problemCluster(), 2);
}

TEST(GtspInstance, CoveringToursMustCoverEveryCluster) {
  Instance inst(cap(4, 4));
  inst.reset(ClusterModel::kCovering);
  const ClusterId c01[] = {0, 1, 1};  // duplicates are ignored
  const ClusterId c12[] = {1, 2};
  const ClusterId c3[] = {3};
  ASSERT_EQ(inst.addCoveringVertex(c01, Point3{0, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addCoveringVertex(c12, Point3{1, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addCoveringVertex(c3, Point3{0, 1, 0}), Status::kOk);
  EXPECT_EQ(inst.clustersOf(0).size(), 2u);
  EXPECT_EQ(inst.clusterSize(1), 2);
  const VertexId partial[] = {0, 2};
  EXPECT_EQ(inst.checkTour(partial), Status::kInvalidTour);
  const VertexId full[] = {0, 1, 2};
  EXPECT_EQ(inst.checkTour(full), Status::kOk);
  const VertexId repeated[] = {0, 1, 2, 1};
  EXPECT_EQ(inst.checkTour(repeated), Status::kInvalidTour);
  EXPECT_NEAR(inst.tourCost(full), 1.0 + std::sqrt(2.0) + 1.0, 1e-12);
}

}  // namespace
}  // namespace gatsbi::gtsp
