#pragma once
// Shared vocabulary of the GTSP module: ids, costs, capacities and the reasons things fail.
#include <cstdint>
#include <limits>

namespace gatsbi::gtsp {

using VertexId = std::int32_t;
using ClusterId = std::int32_t;
// Costs are travel lengths (metres onboard, integer TSPLIB units in the benchmark). An edge that
// cannot be flown (no collision-free path) costs kInfiniteCost.
using Cost = double;
inline constexpr VertexId kNoVertex = -1;
inline constexpr ClusterId kNoCluster = -1;
inline constexpr Cost kInfiniteCost = std::numeric_limits<Cost>::infinity();

struct Point3 {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
};

// How vertices relate to clusters.
//  kPartition: every vertex belongs to exactly one cluster; a tour visits exactly one vertex of
//              every cluster (the paper's reduction: a vertex per (viewpoint, voxel) pair).
//  kCovering:  a vertex covers a set of clusters; a tour covers every cluster at least once
//              (a vertex per viewpoint: fewer vertices, shorter tours).
enum class ClusterModel : std::uint8_t { kPartition, kCovering };

// Fixed capacities: an Instance and a solver allocate for these at construction and never again.
struct Capacity {
  std::int32_t max_vertices = 0;
  std::int32_t max_clusters = 0;
  // kCovering only: total number of (vertex, covered cluster) pairs. 0 means max_vertices * 8.
  std::int32_t max_memberships = 0;
};

enum class Status : std::uint8_t {
  kOk = 0,
  kCapacityExceeded,    // more vertices, clusters or memberships than the configured capacity
  kInvalidVertex,       // a vertex id out of range
  kInvalidCluster,      // a cluster id out of range (negative or beyond capacity)
  kInvalidCost,         // a negative or NaN edge cost
  kWrongModel,          // a call that does not fit the instance's ClusterModel
  kNoClusters,          // nothing to visit
  kEmptyCluster,        // a cluster without vertices can never be visited
  kUnreachableCluster,  // every edge into (or out of) a cluster costs kInfiniteCost
  kNotLoaded,           // solve() before load()
  kInvalidTour,         // a seed tour that is not a feasible tour of the loaded instance
  kNoFiniteTour,        // the best tour found still uses an edge of infinite cost
  kParseError,          // GTSP-LIB text that does not parse (the reader says where and why)
};

constexpr const char* toString(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kCapacityExceeded: return "capacity exceeded";
    case Status::kInvalidVertex: return "invalid vertex id";
    case Status::kInvalidCluster: return "invalid cluster id";
    case Status::kInvalidCost: return "invalid (negative or NaN) cost";
    case Status::kWrongModel: return "call does not fit the cluster model";
    case Status::kNoClusters: return "no clusters";
    case Status::kEmptyCluster: return "empty cluster";
    case Status::kUnreachableCluster: return "unreachable cluster (all edges infinite)";
    case Status::kNotLoaded: return "no instance loaded";
    case Status::kInvalidTour: return "infeasible seed tour";
    case Status::kNoFiniteTour: return "no tour of finite cost found";
    case Status::kParseError: return "parse error";
  }
  return "unknown";
}

}  // namespace gatsbi::gtsp
