#pragma once
// A GTSP instance: vertices, the clusters they belong to (partition) or cover (covering), and a
// full cost matrix, possibly asymmetric. Built incrementally by the module that reduces the
// inspection problem (viewpoints x BN voxels) or by the GTSP-LIB reader.
//
// Memory: everything is allocated in the constructor for the given Capacity (the cost matrix is
// max_vertices^2 Costs); no call after that allocates. Overflow is rejected with a Status.
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "core/gtsp/types.hpp"

namespace gatsbi::gtsp {

class Instance {
 public:
  explicit Instance(const Capacity& capacity);

  // Forgets every vertex and cluster; the capacity stays.
  void reset(ClusterModel model = ClusterModel::kPartition);

  // Declares clusters 0..count-1 (clusters also appear implicitly when a vertex names them).
  Status setClusterCount(ClusterId count);

  // kPartition. With a point, the costs to and from every existing vertex are the Euclidean
  // distances (metres); without one they are kInfiniteCost until setCost() says otherwise.
  Status addVertex(ClusterId cluster, const Point3& p_m, VertexId* id = nullptr);
  Status addVertex(ClusterId cluster, VertexId* id = nullptr);
  // kCovering: a vertex that covers every cluster in `clusters` (duplicates are ignored).
  Status addCoveringVertex(std::span<const ClusterId> clusters, const Point3& p_m, VertexId* id = nullptr);
  Status addCoveringVertex(std::span<const ClusterId> clusters, VertexId* id = nullptr);
  // Adds a vertex at p_m in a new cluster of its own and makes it the start: every tour then
  // passes through it and solvers report tours beginning there (the vehicle's position).
  Status addStartVertex(const Point3& p_m, VertexId* id = nullptr);
  // Makes an existing vertex the start (it should be alone in its cluster to be forced).
  Status setStartVertex(VertexId v);
  // Turns the closed tour into an open path from the start: every edge into the start vertex
  // costs 0 (makes the instance asymmetric). Call after the vertices are added.
  Status makeOpenPathFromStart();
  // A cost per visit (metres: e.g. the time a stop takes at cruise speed), so that tours with
  // fewer stops win when stops cost time. Half of it is added at each end of every finite edge that
  // is not the start (symmetric instances stay symmetric; a closed tour pays it once per visited
  // vertex). Call after the vertices are added and before makeOpenPathFromStart(); a negative or
  // non-finite cost is refused. setCost() takes whole edge costs: a caller that replaces an edge's
  // travel part adds edgeVisitCost() itself.
  Status addVisitCost(Cost per_visit);
  Cost visitCost() const { return visit_cost_; }
  Cost edgeVisitCost(VertexId from, VertexId to) const {
    return 0.5 * visit_cost_ * (static_cast<double>(from != start_) + static_cast<double>(to != start_));
  }
  // The edge without its visit part (never below 0: edges into the start of an open path are 0).
  Cost travelCost(VertexId from, VertexId to) const { return std::max(0.0, cost(from, to) - edgeVisitCost(from, to)); }

  // Overrides one directed edge (e.g. with an RRT* length, or kInfiniteCost for no path).
  Status setCost(VertexId from, VertexId to, Cost cost);
  Status setSymmetricCost(VertexId a, VertexId b, Cost cost);

  Cost cost(VertexId from, VertexId to) const {
    return costs_[static_cast<std::size_t>(from) * stride_ + static_cast<std::size_t>(to)];
  }
  const Cost* costRow(VertexId from) const { return costs_.data() + static_cast<std::size_t>(from) * stride_; }

  ClusterModel model() const { return model_; }
  std::int32_t vertexCount() const { return n_; }
  std::int32_t clusterCount() const { return m_; }
  const Capacity& capacity() const { return capacity_; }
  VertexId startVertex() const { return start_; }
  const Point3& point(VertexId v) const { return points_[static_cast<std::size_t>(v)]; }
  // The clusters a vertex belongs to (kPartition: exactly one) or covers (kCovering).
  std::span<const ClusterId> clustersOf(VertexId v) const {
    const auto b = static_cast<std::size_t>(member_start_[static_cast<std::size_t>(v)]);
    const auto e = static_cast<std::size_t>(member_start_[static_cast<std::size_t>(v) + 1]);
    return {members_.data() + b, e - b};
  }
  ClusterId clusterOf(VertexId v) const { return members_[static_cast<std::size_t>(member_start_[static_cast<std::size_t>(v)])]; }
  // Vertices in (or covering) the cluster.
  std::int32_t clusterSize(ClusterId c) const { return cluster_size_[static_cast<std::size_t>(c)]; }
  // True when cost(a, b) == cost(b, a) for every pair: O(1), from a count of asymmetric pairs
  // that addVertex() (always symmetric) and setCost() keep up to date.
  bool isSymmetric() const { return asymmetric_pairs_ == 0; }
  // The same for every pair without the start vertex (an open path from the start is
  // asymmetric only in the start's column): O(1), from the count of those pairs.
  bool isSymmetricAwayFromStart() const { return asymmetric_pairs_ == asymmetric_start_pairs_; }
  // The same by scanning the matrix (O(n^2)), for tests.
  bool isSymmetricSlow() const;

  // Checks that the instance can be solved at all: clusters exist, none is empty, none is cut
  // off by infinite costs. On failure problemCluster() names the offending cluster.
  Status validate() const;
  ClusterId problemCluster() const { return problem_cluster_; }

  // Feasibility of a tour (a cyclic vertex sequence): kPartition needs exactly one vertex of
  // every cluster, kCovering every cluster covered at least once and no vertex twice; a start
  // vertex must be part of it. Allocation-free (uses preallocated scratch; not thread-safe).
  Status checkTour(std::span<const VertexId> tour) const;
  // Length of the closed tour, summed in order (kInfiniteCost if an edge is infinite).
  Cost tourCost(std::span<const VertexId> tour) const;

 private:
  Status addMember(std::span<const ClusterId> clusters, const Point3* p_m, VertexId* id);

  Capacity capacity_;
  std::size_t stride_;
  ClusterModel model_ = ClusterModel::kPartition;
  std::int32_t n_ = 0;
  std::int32_t m_ = 0;
  std::int32_t memberships_ = 0;
  VertexId start_ = kNoVertex;
  Cost visit_cost_ = 0.0;
  std::int64_t asymmetric_pairs_ = 0;  // unordered pairs {a, b} with cost(a, b) != cost(b, a)
  std::int64_t asymmetric_start_pairs_ = 0;  // those of them with the start vertex
  std::vector<Cost> costs_;
  std::vector<Point3> points_;
  std::vector<std::uint8_t> has_point_;
  std::vector<std::int32_t> member_start_;
  std::vector<ClusterId> members_;
  std::vector<std::int32_t> cluster_size_;
  mutable std::vector<std::int32_t> scratch_;  // per cluster, for checkTour()/validate()
  mutable std::vector<std::int32_t> scratch_v_;  // per vertex, for checkTour()
  mutable ClusterId problem_cluster_ = kNoCluster;
};

}  // namespace gatsbi::gtsp
