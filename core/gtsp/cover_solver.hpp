#pragma once
// Anytime solver for the covering variant (ClusterModel::kCovering): a closed tour of distinct
// vertices such that every cluster is covered by at least one of them. A viewpoint that sees
// several voxels is one vertex, so tours are shorter and instances smaller than the partition
// reduction. Iterated local search:
//   construction / repair: cover a random uncovered cluster with the vertex of least
//     insertion cost per newly covered cluster, at its cheapest position;
//   local search: drop redundant vertices, replace a vertex by one that covers what only it
//     covers (at that vertex's best position), move a vertex, 2-opt (asymmetric-exact);
//   perturbation: a segment exchange (double bridge, as in Solver) or the removal of a few
//     random vertices and a repair; accept like Solver (annealed with the budget used).
// Budget, determinism, warm start and memory rules are those of Solver (see solver.hpp).
#include <cstdint>
#include <span>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/gtsp/anneal.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/rng.hpp"
#include "core/gtsp/solver.hpp"
#include "core/gtsp/tour_solver.hpp"
#include "core/gtsp/types.hpp"

namespace gatsbi::gtsp {

class CoverSolver final : public TourSolver {
 public:
  static constexpr std::uint64_t kPollWorkUnits = SolveMeter::kPollWorkUnits;

  explicit CoverSolver(const SolverConfig& config);
  Status load(const Instance& instance) override;
  Status warmStart(std::span<const VertexId> tour) override;
  Status warmStartPartial(std::span<const VertexId> order) override;
  Status updateCost(VertexId from, VertexId to, Cost cost) override;
  void reseed(std::uint64_t seed) override { rng_.reseed(seed); }
  SolveResult solve(exec::Budget& budget) override;

  bool hasTour() const override { return has_tour_; }
  Cost bestCost() const override;
  std::span<const VertexId> bestTour() const override { return {best_tour_.data(), has_tour_ ? static_cast<std::size_t>(best_len_) : 0}; }

  // With SolverConfig::cover_check_cache: how many cached values were compared, how many differed.
  struct CacheChecks {
    std::uint64_t compared = 0;
    std::uint64_t wrong = 0;
  };
  const CacheChecks& cacheChecks() const { return checks_; }

 private:
  double d(std::int32_t a, std::int32_t b) const { return d_[static_cast<std::size_t>(a) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(b)]; }
  std::int32_t wrap(std::int32_t p) const { return p < 0 ? p + len_ : (p >= len_ ? p - len_ : p); }
  std::int32_t at(std::int32_t p) const { return seq_[static_cast<std::size_t>(wrap(p))]; }
  bool shouldStop() { return meter_.shouldStop(); }
  double recomputeCost() const;
  void recomputePrefix();
  double insertion(std::int32_t v, std::int32_t skip, std::int32_t& after);
  // The cost saved by taking the vertex at position p out of the tour.
  double removalGain(std::int32_t p) const;
  void ensureEdges();
  void refreshEdge(std::int32_t p) { edge_[static_cast<std::size_t>(wrap(p))] = d(at(p), at(p + 1)); }
  void insertAfter(std::int32_t p, std::int32_t v);
  void removeAt(std::int32_t p);
  void repair();
  // The current, accepted and best tour: `order` (repeats and ids out of range skipped); partial:
  // after the start vertex, then repaired to cover every cluster.
  void seed(std::span<const VertexId> order, bool partial);
  bool dropPass();
  bool replacePass();
  bool twoOptPass();
  void localSearch();
  void perturb();
  void saveBest();
  void exportBest();

  SolverConfig config_;
  std::int32_t max_n_;
  std::int32_t max_m_;
  std::int32_t max_members_;
  Rng rng_;
  const Instance* instance_ = nullptr;
  std::int32_t n_ = 0;
  std::int32_t m_ = 0;
  std::int32_t start_ = kNoVertex;
  bool symmetric_ = true;
  double penalty_ = 0.0;
  double eps_ = 0.0;
  std::vector<double> d_;
  std::vector<std::int32_t> vstart_;  // clusters covered by each vertex (CSR)
  std::vector<std::int32_t> vcl_;
  std::vector<std::int32_t> cstart_;  // vertices covering each cluster (CSR)
  std::vector<std::int32_t> cvert_;

  std::int32_t len_ = 0;
  std::vector<std::int32_t> seq_;
  std::vector<std::int32_t> pos_;  // position of a vertex in seq_, -1 when out
  std::vector<std::int32_t> cnt_;  // tour vertices covering each cluster
  std::int32_t uncovered_ = 0;
  double cost_ = 0.0;
  std::vector<std::int32_t> acc_seq_;
  std::int32_t acc_len_ = 0;
  double acc_cost_ = 0.0;
  std::vector<std::int32_t> best_seq_;
  std::int32_t best_len_ = 0;
  double best_cost_ = 0.0;
  std::vector<VertexId> best_tour_;
  bool has_tour_ = false;

  // The tour's edge costs, edge_[p] = d(at(p), at(p + 1)), while edges_ok_: insertAfter() and
  // removeAt() keep them, 2-opt refreshes what it reverses, anything else rewriting the tour
  // clears the flag and the next pass that reads them rebuilds them. Read from here, a tour
  // edge is not a cache miss on a matrix of tens of megabytes.
  std::vector<double> edge_;
  bool edges_ok_ = false;
  // d(a, b) == d(b, a) whenever neither is the start (an open path: only edges into the start
  // differ): an insertion then reads both of its new edges from the inserted vertex's row.
  // asym_away_ counts the pairs that break it (-1: not known, mirror_ stays false).
  bool mirror_ = false;
  std::int64_t asym_away_ = -1;
  CacheChecks checks_;
  void checkCache(std::int32_t v);
  std::vector<double> fwd_;
  std::vector<double> bwd_;
  std::vector<std::int32_t> tmp_;

  SolveMeter meter_;  // as in Solver: budget accounting and the call's progress (annealing)
  std::uint64_t iterations_ = 0;
  double temperature() const;
};

}  // namespace gatsbi::gtsp
