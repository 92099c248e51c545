#include "core/gtsp/cover_solver.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::gtsp {
namespace {
constexpr double kHuge = 1e300;
constexpr std::int32_t kMaxReplaceCandidates = 32;
}  // namespace

CoverSolver::CoverSolver(const SolverConfig& config)
    : config_(config),
      max_n_(std::max(config.capacity.max_vertices, 1)),
      max_m_(std::max(config.capacity.max_clusters, 1)),
      max_members_(config.capacity.max_memberships > 0 ? config.capacity.max_memberships : max_n_ * 8),
      rng_(config.seed) {
  const auto n = static_cast<std::size_t>(max_n_);
  const auto m = static_cast<std::size_t>(max_m_);
  const auto k = static_cast<std::size_t>(std::max(max_members_, max_n_));
  d_.assign(n * n, 0.0);
  vstart_.assign(n + 1, 0);
  vcl_.assign(k, 0);
  cstart_.assign(m + 1, 0);
  cvert_.assign(k, 0);
  seq_.assign(n, 0);
  pos_.assign(n, -1);
  cnt_.assign(m, 0);
  acc_seq_.assign(n, 0);
  best_seq_.assign(n, 0);
  best_tour_.assign(n, kNoVertex);
  edge_.assign(n + 1, 0.0);
  fwd_.assign(n + 1, 0.0);
  bwd_.assign(n + 1, 0.0);
  tmp_.assign(std::max(n, m) + 1, 0);
}

double CoverSolver::temperature() const {
  // Solver's schedule: accept_temperature x the mean edge of the best tour, falling
  // geometrically to accept_temperature_end of it as the budget runs out.
  return meter_.temperature(config_.accept_temperature * best_cost_ / best_len_, config_.accept_temperature_end);
}

Status CoverSolver::load(const Instance& instance) {
  instance_ = nullptr;
  has_tour_ = false;
  if (instance.model() != ClusterModel::kCovering) return Status::kWrongModel;
  const std::int32_t n = instance.vertexCount(), m = instance.clusterCount();
  if (n == 0 || m == 0) return Status::kNoClusters;
  if (n > max_n_ || m > max_m_) return Status::kCapacityExceeded;
  std::int64_t members = 0;
  for (VertexId v = 0; v < n; ++v) members += static_cast<std::int64_t>(instance.clustersOf(v).size());
  if (members > static_cast<std::int64_t>(vcl_.size())) return Status::kCapacityExceeded;
  for (ClusterId c = 0; c < m; ++c) {
    if (instance.clusterSize(c) == 0) return Status::kEmptyCluster;
  }
  n_ = n;
  m_ = m;
  std::int32_t k = 0;
  std::fill(cstart_.begin(), cstart_.begin() + m_ + 1, 0);
  for (VertexId v = 0; v < n_; ++v) {
    vstart_[static_cast<std::size_t>(v)] = k;
    for (ClusterId c : instance.clustersOf(v)) {
      vcl_[static_cast<std::size_t>(k++)] = c;
      ++cstart_[static_cast<std::size_t>(c) + 1];
    }
  }
  vstart_[static_cast<std::size_t>(n_)] = k;
  for (ClusterId c = 0; c < m_; ++c) cstart_[static_cast<std::size_t>(c) + 1] += cstart_[static_cast<std::size_t>(c)];
  std::copy(cstart_.begin(), cstart_.begin() + m_, tmp_.begin());
  for (VertexId v = 0; v < n_; ++v) {
    for (std::int32_t i = vstart_[static_cast<std::size_t>(v)]; i < vstart_[static_cast<std::size_t>(v) + 1]; ++i) {
      cvert_[static_cast<std::size_t>(tmp_[static_cast<std::size_t>(vcl_[static_cast<std::size_t>(i)])]++)] = v;
    }
  }
  double max_finite = 0.0;
  bool any_infinite = false;
  for (VertexId a = 0; a < n_; ++a) {
    const Cost* row = instance.costRow(a);
    double* out = d_.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(n_);
    for (VertexId b = 0; b < n_; ++b) {
      const Cost c = a == b ? 0.0 : row[b];
      out[b] = c;
      any_infinite = any_infinite || c == kInfiniteCost;
      if (c != kInfiniteCost) max_finite = std::max(max_finite, c);
    }
  }
  penalty_ = std::max((max_finite + 1.0) * static_cast<double>(n_ + 2), 1.0);
  eps_ = 1e-9 * std::max(max_finite, 1e-3);
  if (any_infinite) {
    for (std::size_t i = 0; i < static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_); ++i) {
      if (d_[i] == kInfiniteCost) d_[i] = penalty_;
    }
    const Status reach = instance.validate();
    if (reach != Status::kOk) return reach;
  }
  start_ = instance.startVertex();
  // The instance's counts are of its costs; the copy differs only on the diagonal (0) and where
  // they are infinite (the penalty both ways), so both properties carry over (O(1), no scan of
  // the transposed matrix: a cache miss per pair on a symmetric 3000-vertex instance).
  symmetric_ = instance.isSymmetric();
  mirror_ = instance.isSymmetricAwayFromStart();
  asym_away_ = mirror_ ? 0 : -1;
  instance_ = &instance;
  iterations_ = 0;
  len_ = 0;
  edges_ok_ = false;
  return Status::kOk;
}

double CoverSolver::recomputeCost() const {
  if (len_ < 2) return 0.0;
  double total = 0.0;
  for (std::int32_t p = 0; p < len_; ++p) total += d(at(p), at(p + 1));
  return total;
}

void CoverSolver::recomputePrefix() {
  fwd_[0] = 0.0;
  bwd_[0] = 0.0;
  for (std::int32_t p = 0; p < len_; ++p) {
    const std::int32_t a = at(p), b = at(p + 1);
    fwd_[static_cast<std::size_t>(p) + 1] = fwd_[static_cast<std::size_t>(p)] + d(a, b);
    bwd_[static_cast<std::size_t>(p) + 1] = bwd_[static_cast<std::size_t>(p)] + d(b, a);
  }
}

void CoverSolver::ensureEdges() {
  if (edges_ok_) {
    if (config_.cover_check_cache) checkCache(kNoVertex);
    return;
  }
  for (std::int32_t p = 0; p < len_; ++p) refreshEdge(p);
  edges_ok_ = true;
}

void CoverSolver::checkCache(std::int32_t v) {
  for (std::int32_t p = 0; p < len_; ++p) {
    ++checks_.compared;
    checks_.wrong += static_cast<std::uint64_t>(edge_[static_cast<std::size_t>(p)] != d(at(p), at(p + 1)));
  }
  if (v == kNoVertex || !mirror_ || v == start_) return;
  for (std::int32_t u = 0; u < n_; ++u) {
    if (u == start_) continue;
    ++checks_.compared;
    checks_.wrong += static_cast<std::uint64_t>(d(u, v) != d(v, u));
  }
}

double CoverSolver::removalGain(std::int32_t p) const {
  // edge_ holds d(at(p - 1), v) and d(v, at(p + 1)); with two vertices they are the whole tour.
  const double out = edge_[static_cast<std::size_t>(wrap(p - 1))] + edge_[static_cast<std::size_t>(p)];
  return len_ == 2 ? out : out - d(at(p - 1), at(p + 1));
}

// Cheapest place for v in the tour without the vertex at position skip (-1: none). Returns the
// added cost; after is the vertex to insert behind (kNoVertex for an empty tour).
double CoverSolver::insertion(std::int32_t v, std::int32_t skip, std::int32_t& after) {
  after = kNoVertex;
  const std::int32_t others = len_ - (skip >= 0 ? 1 : 0);
  if (others <= 0) return 0.0;
  ensureEdges();
  if (config_.cover_check_cache) checkCache(v);
  // The same sums as d(u, v) + d(v, w) - d(u, w) term by term: d(u, v) is v's row at u where the
  // costs mirror, d(u, w) a tour edge but beside the skipped position.
  const double* row_v = d_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(n_);
  const bool mirrored = mirror_ && v != start_;
  double best = kHuge;
  for (std::int32_t p = 0; p < len_; ++p) {
    if (p == skip) continue;
    const std::int32_t u = at(p);
    const bool before_skip = wrap(p + 1) == skip;
    const std::int32_t w = before_skip ? at(p + 2) : at(p + 1);
    const double uv = mirrored && u != start_ ? row_v[u] : d(u, v);
    const double uw = before_skip ? d(u, w) : edge_[static_cast<std::size_t>(p)];
    const double c = uv + row_v[w] - uw;
    if (c < best) {
      best = c;
      after = u;
    }
  }
  meter_.add(static_cast<std::uint64_t>(len_));
  return best;
}

void CoverSolver::insertAfter(std::int32_t p, std::int32_t v) {
  const std::int32_t where = len_ == 0 ? 0 : p + 1;
  for (std::int32_t i = len_; i > where; --i) {
    seq_[static_cast<std::size_t>(i)] = seq_[static_cast<std::size_t>(i) - 1];
    pos_[static_cast<std::size_t>(seq_[static_cast<std::size_t>(i)])] = i;
  }
  seq_[static_cast<std::size_t>(where)] = v;
  pos_[static_cast<std::size_t>(v)] = where;
  ++len_;
  if (edges_ok_) {
    for (std::int32_t i = len_ - 1; i > where; --i) edge_[static_cast<std::size_t>(i)] = edge_[static_cast<std::size_t>(i) - 1];
    refreshEdge(where - 1);
    refreshEdge(where);
  }
  for (std::int32_t i = vstart_[static_cast<std::size_t>(v)]; i < vstart_[static_cast<std::size_t>(v) + 1]; ++i) {
    if (cnt_[static_cast<std::size_t>(vcl_[static_cast<std::size_t>(i)])]++ == 0) --uncovered_;
  }
}

void CoverSolver::removeAt(std::int32_t p) {
  const std::int32_t v = seq_[static_cast<std::size_t>(p)];
  for (std::int32_t i = p; i + 1 < len_; ++i) {
    seq_[static_cast<std::size_t>(i)] = seq_[static_cast<std::size_t>(i) + 1];
    pos_[static_cast<std::size_t>(seq_[static_cast<std::size_t>(i)])] = i;
  }
  --len_;
  pos_[static_cast<std::size_t>(v)] = -1;
  if (edges_ok_ && len_ > 0) {
    for (std::int32_t i = p; i < len_; ++i) edge_[static_cast<std::size_t>(i)] = edge_[static_cast<std::size_t>(i) + 1];
    refreshEdge(p - 1);
  }
  for (std::int32_t i = vstart_[static_cast<std::size_t>(v)]; i < vstart_[static_cast<std::size_t>(v) + 1]; ++i) {
    if (--cnt_[static_cast<std::size_t>(vcl_[static_cast<std::size_t>(i)])] == 0) ++uncovered_;
  }
}

void CoverSolver::repair() {
  while (uncovered_ > 0) {
    std::int32_t c = rng_.below(m_);
    while (cnt_[static_cast<std::size_t>(c)] != 0) c = c + 1 == m_ ? 0 : c + 1;
    double best = kHuge;
    std::int32_t best_v = kNoVertex, best_after = kNoVertex;
    for (std::int32_t i = cstart_[static_cast<std::size_t>(c)]; i < cstart_[static_cast<std::size_t>(c) + 1]; ++i) {
      const std::int32_t w = cvert_[static_cast<std::size_t>(i)];
      std::int32_t newly = 0;
      for (std::int32_t j = vstart_[static_cast<std::size_t>(w)]; j < vstart_[static_cast<std::size_t>(w) + 1]; ++j) {
        newly += cnt_[static_cast<std::size_t>(vcl_[static_cast<std::size_t>(j)])] == 0 ? 1 : 0;
      }
      std::int32_t after = kNoVertex;
      const double score = insertion(w, -1, after) / newly;
      if (score < best) {
        best = score;
        best_v = w;
        best_after = after;
      }
    }
    insertAfter(best_after == kNoVertex ? 0 : pos_[static_cast<std::size_t>(best_after)], best_v);
  }
}

bool CoverSolver::dropPass() {
  ensureEdges();
  bool any = false;
  for (std::int32_t i = 0; i < len_ && len_ > 1;) {
    const std::int32_t v = seq_[static_cast<std::size_t>(i)];
    bool redundant = v != start_;
    for (std::int32_t j = vstart_[static_cast<std::size_t>(v)]; j < vstart_[static_cast<std::size_t>(v) + 1] && redundant; ++j) {
      redundant = cnt_[static_cast<std::size_t>(vcl_[static_cast<std::size_t>(j)])] >= 2;
    }
    if (redundant) {
      const double gain = removalGain(i);
      if (gain > eps_) {
        removeAt(i);
        cost_ -= gain;
        any = true;
        continue;
      }
    }
    ++i;
  }
  meter_.add(static_cast<std::uint64_t>(len_));
  return any;
}

bool CoverSolver::replacePass() {
  ensureEdges();
  bool any = false;
  for (std::int32_t i = 0; i < len_ && len_ > 1; ++i) {
    if (shouldStop()) return any;
    const std::int32_t v = seq_[static_cast<std::size_t>(i)];
    if (v == start_) continue;
    const double gain = removalGain(i);
    // Clusters only v covers: a replacement must cover all of them.
    std::int32_t first_critical = kNoCluster, critical = 0;
    for (std::int32_t j = vstart_[static_cast<std::size_t>(v)]; j < vstart_[static_cast<std::size_t>(v) + 1]; ++j) {
      const std::int32_t c = vcl_[static_cast<std::size_t>(j)];
      if (cnt_[static_cast<std::size_t>(c)] == 1) {
        if (first_critical == kNoCluster) first_critical = c;
        ++critical;
      }
    }
    double best = gain - eps_;
    std::int32_t best_v = kNoVertex, best_after = kNoVertex;
    std::int32_t after = kNoVertex;
    double ins = insertion(v, i, after);
    if (ins < best) {
      best = ins;
      best_v = v;
      best_after = after;
    }
    if (first_critical != kNoCluster) {
      std::int32_t tried = 0;
      const std::int32_t cb = cstart_[static_cast<std::size_t>(first_critical)];
      const std::int32_t ce = cstart_[static_cast<std::size_t>(first_critical) + 1];
      const std::int32_t offset = ce - cb > kMaxReplaceCandidates ? rng_.below(ce - cb) : 0;
      for (std::int32_t t = 0; t < ce - cb && tried < kMaxReplaceCandidates; ++t) {
        const std::int32_t w = cvert_[static_cast<std::size_t>(cb + (t + offset) % (ce - cb))];
        if (pos_[static_cast<std::size_t>(w)] >= 0) continue;
        // w covers every critical cluster of v?
        std::int32_t covered = 0;
        for (std::int32_t j = vstart_[static_cast<std::size_t>(w)]; j < vstart_[static_cast<std::size_t>(w) + 1]; ++j) {
          const std::int32_t c = vcl_[static_cast<std::size_t>(j)];
          if (cnt_[static_cast<std::size_t>(c)] != 1) continue;
          for (std::int32_t q = vstart_[static_cast<std::size_t>(v)]; q < vstart_[static_cast<std::size_t>(v) + 1]; ++q) {
            if (vcl_[static_cast<std::size_t>(q)] == c) {
              ++covered;
              break;
            }
          }
        }
        meter_.add(static_cast<std::uint64_t>(vstart_[static_cast<std::size_t>(w) + 1] - vstart_[static_cast<std::size_t>(w)]));
        if (covered != critical) continue;
        ++tried;
        ins = insertion(w, i, after);
        if (ins < best) {
          best = ins;
          best_v = w;
          best_after = after;
        }
      }
    }
    if (best_v == kNoVertex) continue;
    removeAt(i);
    insertAfter(pos_[static_cast<std::size_t>(best_after)], best_v);
    cost_ += best - gain;
    any = true;
  }
  return any;
}

bool CoverSolver::twoOptPass() {
  if (len_ < 4) return false;
  bool any = false;
  recomputePrefix();
  ensureEdges();
  for (std::int32_t i = 0; i < len_; ++i) {
    if (shouldStop()) return any;
    for (std::int32_t j = i + 2; j < len_; ++j) {
      if (i == 0 && j == len_ - 1) continue;
      const std::int32_t a = at(i), b = at(i + 1), c = at(j), e = at(j + 1);
      double delta = d(a, c) + d(b, e) - edge_[static_cast<std::size_t>(i)] - edge_[static_cast<std::size_t>(j)];
      if (!symmetric_) {
        delta += (bwd_[static_cast<std::size_t>(j)] - bwd_[static_cast<std::size_t>(i) + 1]) -
                 (fwd_[static_cast<std::size_t>(j)] - fwd_[static_cast<std::size_t>(i) + 1]);
      }
      if (delta < -eps_) {
        std::reverse(seq_.begin() + i + 1, seq_.begin() + j + 1);
        for (std::int32_t t = i + 1; t <= j; ++t) pos_[static_cast<std::size_t>(seq_[static_cast<std::size_t>(t)])] = t;
        for (std::int32_t t = i; t <= j; ++t) refreshEdge(t);
        cost_ += delta;
        any = true;
        recomputePrefix();
      }
    }
    meter_.add(static_cast<std::uint64_t>(len_));
  }
  return any;
}

void CoverSolver::localSearch() {
  bool any = true;
  while (any && !shouldStop()) {
    any = dropPass();
    any = replacePass() || any;
    any = twoOptPass() || any;
  }
  cost_ = recomputeCost();
}

void CoverSolver::perturb() {
  const std::int32_t movable = len_ - (start_ != kNoVertex ? 1 : 0);
  if (movable <= 0) return;
  if (len_ >= 8 && config_.cover_double_bridge > 0.0 && rng_.unit() < config_.cover_double_bridge) {
    // Segment exchange (double bridge) ... a | B | C | d ... -> ... a | C | B | d ..., sizes as
    // in Solver; the start vertex may move inside the tour (the tour is exported from it).
    const std::int32_t cap = std::max(1, static_cast<std::int32_t>(config_.bridge_fraction * ((len_ - 2) / 2)));
    const std::int32_t lb = 1 + rng_.below(cap), lc = 1 + rng_.below(cap);
    const std::int32_t s0 = rng_.below(len_);
    for (std::int32_t t = 0; t < lb + lc; ++t) tmp_[static_cast<std::size_t>(t)] = at(s0 + t);
    std::int32_t w = 0;
    for (std::int32_t t = 0; t < lc; ++t) seq_[static_cast<std::size_t>(wrap(s0 + w++))] = tmp_[static_cast<std::size_t>(lb + t)];
    for (std::int32_t t = 0; t < lb; ++t) seq_[static_cast<std::size_t>(wrap(s0 + w++))] = tmp_[static_cast<std::size_t>(t)];
    for (std::int32_t t = 0; t < lb + lc; ++t) pos_[static_cast<std::size_t>(at(s0 + t))] = wrap(s0 + t);
    edges_ok_ = false;
    meter_.add(static_cast<std::uint64_t>(lb + lc));
    cost_ = recomputeCost();
    return;
  }
  const std::int32_t cap = std::max(1, std::min(config_.max_removal, static_cast<std::int32_t>(config_.removal_fraction * len_)));
  const std::int32_t r = std::min(movable, 1 + rng_.below(cap));
  for (std::int32_t t = 0; t < r; ++t) {
    std::int32_t p = rng_.below(len_);
    if (seq_[static_cast<std::size_t>(p)] == start_) p = wrap(p + 1);
    removeAt(p);
  }
  repair();
  cost_ = recomputeCost();
}

void CoverSolver::saveBest() {
  std::copy(seq_.begin(), seq_.begin() + len_, best_seq_.begin());
  best_len_ = len_;
  best_cost_ = cost_;
}

void CoverSolver::exportBest() {
  std::int32_t rot = 0;
  for (std::int32_t p = 0; p < best_len_; ++p) {
    if (best_seq_[static_cast<std::size_t>(p)] == start_) rot = p;
  }
  for (std::int32_t i = 0; i < best_len_; ++i) best_tour_[static_cast<std::size_t>(i)] = best_seq_[static_cast<std::size_t>((i + rot) % best_len_)];
}

Cost CoverSolver::bestCost() const {
  if (!has_tour_) return kInfiniteCost;
  return best_cost_ >= penalty_ ? kInfiniteCost : best_cost_;
}

Status CoverSolver::warmStart(std::span<const VertexId> tour) {
  if (instance_ == nullptr) return Status::kNotLoaded;
  if (tour.empty() || tour.size() > static_cast<std::size_t>(n_)) return Status::kInvalidTour;
  if (instance_->checkTour(tour) != Status::kOk) return Status::kInvalidTour;
  seed(tour, false);
  return Status::kOk;
}

Status CoverSolver::warmStartPartial(std::span<const VertexId> order) {
  if (instance_ == nullptr) return Status::kNotLoaded;
  seed(order, true);
  return Status::kOk;
}

void CoverSolver::seed(std::span<const VertexId> order, bool partial) {
  len_ = 0;
  edges_ok_ = false;
  uncovered_ = m_;
  std::fill(cnt_.begin(), cnt_.begin() + m_, 0);
  std::fill(pos_.begin(), pos_.begin() + n_, -1);
  if (partial && start_ != kNoVertex) insertAfter(0, start_);
  for (const VertexId v : order) {
    if (v < 0 || v >= n_ || pos_[static_cast<std::size_t>(v)] >= 0) continue;
    insertAfter(len_ - 1, v);
  }
  if (partial) repair();
  cost_ = recomputeCost();
  std::copy(seq_.begin(), seq_.begin() + len_, acc_seq_.begin());
  acc_len_ = len_;
  acc_cost_ = cost_;
  saveBest();
  exportBest();
  has_tour_ = true;
}

Status CoverSolver::updateCost(VertexId from, VertexId to, Cost cost) {
  if (instance_ == nullptr) return Status::kNotLoaded;
  if (from < 0 || from >= n_ || to < 0 || to >= n_) return Status::kInvalidVertex;
  if (std::isnan(cost) || cost < 0.0) return Status::kInvalidCost;
  if (from == to) return Status::kOk;
  if (cost != kInfiniteCost && (cost + 1.0) * static_cast<double>(n_ + 2) > penalty_) {
    const double old = penalty_;
    penalty_ = (cost + 1.0) * static_cast<double>(n_ + 2);
    for (double& x : d_) {
      if (x == old) x = penalty_;
    }
    eps_ = std::max(eps_, 1e-9 * cost);
  }
  const bool was_asymmetric = d(from, to) != d(to, from);
  d_[static_cast<std::size_t>(from) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(to)] = cost == kInfiniteCost ? penalty_ : cost;
  if (d(from, to) != d(to, from)) symmetric_ = false;
  if (asym_away_ >= 0 && from != start_ && to != start_) {
    asym_away_ += static_cast<std::int64_t>(d(from, to) != d(to, from)) - static_cast<std::int64_t>(was_asymmetric);
    mirror_ = asym_away_ == 0;
  }
  edges_ok_ = false;
  if (!has_tour_) return Status::kOk;
  auto costOf = [this](const std::vector<std::int32_t>& s, std::int32_t len) {
    double total = 0.0;
    for (std::int32_t p = 0; len > 1 && p < len; ++p) total += d(s[static_cast<std::size_t>(p)], s[static_cast<std::size_t>((p + 1) % len)]);
    return total;
  };
  best_cost_ = costOf(best_seq_, best_len_);
  acc_cost_ = costOf(acc_seq_, acc_len_);
  cost_ = recomputeCost();
  return Status::kOk;
}

SolveResult CoverSolver::solve(exec::Budget& budget) {
  SolveResult result;
  if (instance_ == nullptr) {
    result.status = Status::kNotLoaded;
    return result;
  }
  meter_.begin(budget);
  const bool had_tour = has_tour_;
  const double best_at_start = best_cost_;
  if (!has_tour_) seed({}, true);  // construction: the start, repaired
  meter_.poll();
  localSearch();
  if (cost_ < best_cost_ - eps_) saveBest();
  if (cost_ < acc_cost_ - eps_) {
    std::copy(seq_.begin(), seq_.begin() + len_, acc_seq_.begin());
    acc_len_ = len_;
    acc_cost_ = cost_;
  }
  // A tour of cost 0 cannot be improved (costs are non-negative).
  while (best_cost_ > 0.0 && !shouldStop()) {
    ++iterations_;
    perturb();
    localSearch();
    if (cost_ < best_cost_ - eps_) saveBest();
    bool accept = cost_ < acc_cost_ + eps_;
    if (!accept && config_.accept_temperature > 0.0 && best_len_ > 0) {
      const double t = config_.cover_anneal ? temperature() : config_.accept_temperature * best_cost_ / best_len_;
      accept = rng_.unit() < std::exp(-(cost_ - acc_cost_) / t);
    }
    if (accept) {
      std::copy(seq_.begin(), seq_.begin() + len_, acc_seq_.begin());
      acc_len_ = len_;
      acc_cost_ = cost_;
    } else {
      // Back to the accepted tour: rebuild the coverage counts from scratch.
      len_ = 0;
      edges_ok_ = false;
      uncovered_ = m_;
      std::fill(cnt_.begin(), cnt_.begin() + m_, 0);
      std::fill(pos_.begin(), pos_.begin() + n_, -1);
      for (std::int32_t p = 0; p < acc_len_; ++p) insertAfter(len_ - 1, acc_seq_[static_cast<std::size_t>(p)]);
      cost_ = acc_cost_;
    }
  }
  meter_.poll();
  exportBest();
  result.cost = bestCost();
  result.status = result.cost == kInfiniteCost ? Status::kNoFiniteTour : Status::kOk;
  result.tour = bestTour();
  result.iterations = iterations_;
  result.work_used = meter_.end();
  result.improved = !had_tour || best_cost_ < best_at_start - eps_;
  return result;
}

}  // namespace gatsbi::gtsp
