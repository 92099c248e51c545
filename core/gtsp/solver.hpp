#pragma once
// Anytime solver for the partition GTSP (one vertex of every cluster, closed tour, symmetric or
// asymmetric costs). In-house design, see README.md: cheapest-insertion construction, then an
// iterated local search in which every iteration removes a few clusters (random, segment or
// related removal), reinserts them by cheapest insertion and descends with
//   - cluster reinsertion (remove a cluster, put it back at the best place with its best vertex),
//   - 2-opt on the cluster sequence (exact deltas for asymmetric costs via prefix sums),
//   - Or-opt of short segments,
//   - cluster optimisation "CO" (exact shortest cycle through the fixed cluster order, DP),
// all restricted to k-nearest-cluster candidate lists with don't-look bits. Half the perturbations
// are segment exchanges (double bridges: two adjacent segments of up to half the tour each swap
// places) instead; acceptance is simulated annealing whose temperature falls with the fraction of
// the call's budget used.
//
// Budget: solve() charges one work unit per edge-cost evaluation (in batches) and polls
// exhausted() every kPollWorkUnits units; the same seed and work budget give the same tour.
// The construction of the first tour is not interruptible (bounded, O(n * k) evaluations).
// solve() may be called again: the search resumes from where it stopped (anytime task).
// Memory: everything is allocated in the constructor for SolverConfig::capacity (the solver
// keeps its own cost matrix, max_vertices^2 Costs, in cluster order); nothing is allocated in
// load(), warmStart(), solve() or updateCost().
#include <cstdint>
#include <span>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/gtsp/anneal.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/rng.hpp"
#include "core/gtsp/tour_solver.hpp"
#include "core/gtsp/types.hpp"

namespace gatsbi::gtsp {

struct SolverConfig {
  Capacity capacity;
  std::uint64_t seed = 1;
  std::int32_t neighbour_clusters = 12;  // candidate list length (k nearest clusters)
  // Perturbation: between 1 and clamp(removal_fraction * m, 2, max_removal) clusters per iteration.
  double removal_fraction = 0.3;
  std::int32_t max_removal = 60;
  // Acceptance: a worse tour is accepted with probability exp(-(worse by) / T), T starting at this
  // fraction of the mean edge of the best tour; 0 accepts only tours that are no worse.
  double accept_temperature = 0.8;
  // Annealing: the temperature falls geometrically with the fraction of the budget used (work or
  // time), to this fraction of accept_temperature at the end. 1 (or 0) keeps it constant. A
  // budget with neither a work limit nor a deadline uses the midpoint (start * sqrt(end)).
  double accept_temperature_end = 0.01;
  // After this many iterations without a new best (times m), go back to the best tour.
  double reset_after_per_cluster = 0.0;
  // After this many iterations without a new best (times m), restart the search from a fresh
  // construction (the best tour is kept); 0 never restarts.
  double restart_after_per_cluster = 20.0;
  bool or_opt = true;  // Or-opt moves of 2- and 3-cluster segments in the local search
  // Probability that a perturbation is a segment exchange (a double bridge) of two adjacent
  // segments (sizes: bridge_fraction), instead of a removal and reinsertion.
  double double_bridge = 0.5;
  // Segment exchange sizes: each segment is 1..max(1, bridge_fraction * (m - 2) / 2) clusters
  // (1 lets the two segments span the whole tour: a classic double bridge).
  double bridge_fraction = 1.0;
  // CoverSolver only: probability of a segment exchange (sizes: bridge_fraction) instead of a
  // removal and repair, and whether its temperature follows Solver's schedule (else constant).
  double cover_double_bridge = 0.5;
  bool cover_anneal = true;
  // CoverSolver only, for tests: at every read of its cached tour edges (and of a mirrored cost),
  // compare them with the matrix and count what differs (CoverSolver::cacheChecks()).
  bool cover_check_cache = false;
};

struct SolveResult {
  Status status = Status::kNotLoaded;
  Cost cost = kInfiniteCost;             // of the best tour (kInfiniteCost when it is not finite)
  std::span<const VertexId> tour;        // instance vertex ids, from the start vertex if any
  std::uint64_t iterations = 0;          // search iterations so far (all solve() calls)
  std::uint64_t work_used = 0;           // work units charged by this call
  bool improved = false;                 // this call found a better tour than it started with
};

class Solver final : public TourSolver {
 public:
  static constexpr std::uint64_t kPollWorkUnits = SolveMeter::kPollWorkUnits;

  explicit Solver(const SolverConfig& config);

  // Copies the instance (which must stay unchanged or be mirrored with updateCost() while this
  // solver uses it) and forgets any previous tour. Fails with the instance's validate() reason.
  Status load(const Instance& instance) override;
  // Uses a feasible tour (instance vertex ids, any rotation) as the current and best tour: no
  // later result is worse than it.
  Status warmStart(std::span<const VertexId> tour) override;
  Status warmStartPartial(std::span<const VertexId>) override { return Status::kWrongModel; }
  // Mirrors Instance::setCost() for the loaded instance (lazy edge evaluation); the best tour
  // keeps its order and is re-costed.
  Status updateCost(VertexId from, VertexId to, Cost cost) override;
  void reseed(std::uint64_t seed) override { rng_.reseed(seed); }

  // Improves the tour until the budget is exhausted; builds the first tour if there is none.
  SolveResult solve(exec::Budget& budget) override;

  bool hasTour() const override { return has_tour_; }
  Cost bestCost() const override;
  std::span<const VertexId> bestTour() const override { return {best_tour_.data(), has_tour_ ? static_cast<std::size_t>(m_) : 0}; }

 private:
  double d(std::int32_t a, std::int32_t b) const { return d_[static_cast<std::size_t>(a) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(b)]; }
  std::int32_t wrap(std::int32_t p) const { return p < 0 ? p + len_ : (p >= len_ ? p - len_ : p); }
  std::int32_t vAt(std::int32_t p) const { return choice_[static_cast<std::size_t>(order_[static_cast<std::size_t>(wrap(p))])]; }
  std::int32_t clusterBegin(std::int32_t c) const { return cstart_[static_cast<std::size_t>(c)]; }
  std::int32_t clusterEnd(std::int32_t c) const { return cstart_[static_cast<std::size_t>(c) + 1]; }
  const std::int32_t* neighbours(std::int32_t c) const { return nbr_.data() + static_cast<std::size_t>(c) * static_cast<std::size_t>(k_); }

  bool shouldStop() { return meter_.shouldStop(); }
  double temperature() const;

  void buildNeighbours();
  void selectNeighbours(std::int32_t a);
  void construct();
  void buildTour();
  double recomputeCost() const;
  void recomputePrefix();
  void rebuildPositions();
  void removeAt(std::int32_t p);
  void insertAfter(std::int32_t p, std::int32_t c);
  // Best place for a cluster not in the tour: returns the insertion cost, sets the position to
  // insert after and the vertex.
  double bestInsertion(std::int32_t c, bool limited, std::int32_t& after, std::int32_t& vertex);
  double insertionAt(std::int32_t c, std::int32_t u, std::int32_t w, std::int32_t& vertex);

  bool tryReinsert(std::int32_t c);
  bool tryTwoOpt(std::int32_t c);
  bool tryOrOpt(std::int32_t c);
  void exchangeSegments(std::int32_t s0, std::int32_t lb, std::int32_t lc);
  double twoOptDelta(std::int32_t s, std::int32_t len) const;
  void applyReverse(std::int32_t s, std::int32_t len);
  double segmentForward(std::int32_t s, std::int32_t e) const;
  double segmentBackward(std::int32_t s, std::int32_t e) const;
  bool clusterOptimise();
  void localSearch();
  void perturb();
  void removeClusters(std::int32_t kind);  // 0 random, 1 a tour segment, 2 related clusters
  void doubleBridge();
  void push(std::int32_t c);
  void pushAround(std::int32_t p);
  void saveBest();
  void exportBest();

  SolverConfig config_;
  std::int32_t max_n_;
  std::int32_t max_m_;
  Rng rng_;

  // Loaded instance, internal vertex ids sorted by cluster.
  const Instance* instance_ = nullptr;
  std::int32_t n_ = 0;
  std::int32_t m_ = 0;
  std::int32_t k_ = 0;
  bool symmetric_ = true;
  double penalty_ = 0.0;  // stands in for kInfiniteCost inside the solver
  double eps_ = 0.0;
  std::int32_t smallest_cluster_ = 0;
  std::int32_t start_cluster_ = kNoCluster;
  std::vector<double> d_;
  std::vector<std::int32_t> cstart_;
  std::vector<std::int32_t> cl_;
  std::vector<VertexId> ext_;
  std::vector<std::int32_t> int_;
  std::vector<std::int32_t> nbr_;

  // Current tour: cluster at each position, position of each cluster (-1 when removed), and
  // the chosen (internal) vertex of each cluster.
  std::int32_t len_ = 0;
  std::vector<std::int32_t> order_;
  std::vector<std::int32_t> pos_;
  std::vector<std::int32_t> choice_;
  double cost_ = 0.0;
  // Accepted tour of the iterated search, and the best tour.
  std::vector<std::int32_t> acc_order_;
  std::vector<std::int32_t> acc_choice_;
  double acc_cost_ = 0.0;
  std::vector<std::int32_t> best_order_;
  std::vector<std::int32_t> best_choice_;
  double best_cost_ = 0.0;
  std::vector<VertexId> best_tour_;
  bool has_tour_ = false;

  // Scratch.
  std::vector<double> fwd_;
  std::vector<double> bwd_;
  std::vector<double> dp_;
  std::vector<std::int32_t> pred_;
  std::vector<std::int32_t> co_choice_;
  std::vector<std::int32_t> queue_;
  std::vector<std::uint8_t> queued_;
  std::int32_t q_head_ = 0;
  std::int32_t q_size_ = 0;
  std::vector<std::int32_t> removed_;
  std::vector<std::int32_t> tmp_;
  std::vector<double> cdist_;
  std::vector<double> row_buf_;  // one instance row, streamed in by load()

  SolveMeter meter_;  // budget accounting and this solve() call's progress (annealing)
  std::uint64_t iterations_ = 0;
  std::uint64_t since_best_ = 0;
  std::uint64_t since_restart_ = 0;
};

}  // namespace gatsbi::gtsp
