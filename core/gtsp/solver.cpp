#include "core/gtsp/solver.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::gtsp {
namespace {
constexpr double kHuge = 1e300;
}

Solver::Solver(const SolverConfig& config)
    : config_(config),
      max_n_(std::max(config.capacity.max_vertices, 1)),
      max_m_(std::max(config.capacity.max_clusters, 1)),
      rng_(config.seed) {
  const auto n = static_cast<std::size_t>(max_n_);
  const auto m = static_cast<std::size_t>(max_m_);
  const auto k = static_cast<std::size_t>(std::max(config.neighbour_clusters, 1));
  d_.assign(n * n, 0.0);
  cstart_.assign(m + 1, 0);
  cl_.assign(n, 0);
  ext_.assign(n, kNoVertex);
  int_.assign(n, -1);
  nbr_.assign(m * k, 0);
  order_.assign(m, 0);
  pos_.assign(m, -1);
  choice_.assign(m, 0);
  acc_order_.assign(m, 0);
  acc_choice_.assign(m, 0);
  best_order_.assign(m, 0);
  best_choice_.assign(m, 0);
  best_tour_.assign(m, kNoVertex);
  fwd_.assign(m + 1, 0.0);
  bwd_.assign(m + 1, 0.0);
  dp_.assign(n, 0.0);
  pred_.assign(n, 0);
  co_choice_.assign(m, 0);
  queue_.assign(m, 0);
  queued_.assign(m, 0);
  removed_.assign(m, 0);
  tmp_.assign(std::max(n, m) + 1, 0);
  cdist_.assign(m, 0.0);
  row_buf_.assign(n, 0.0);
}

double Solver::temperature() const {
  // Anneal: the configured start temperature while the budget is fresh, falling geometrically to
  // accept_temperature_end of it as the budget runs out (long budgets explore, the end exploits).
  return meter_.temperature(config_.accept_temperature * best_cost_ / m_, config_.accept_temperature_end);
}

Status Solver::load(const Instance& instance) {
  instance_ = nullptr;
  has_tour_ = false;
  if (instance.model() != ClusterModel::kPartition) return Status::kWrongModel;
  const std::int32_t n = instance.vertexCount();
  const std::int32_t m = instance.clusterCount();
  if (n > max_n_ || m > max_m_) return Status::kCapacityExceeded;
  // Cheap checks here; reachability (O(n^2)) only when an infinite cost is present, below.
  if (n == 0 || m == 0) return Status::kNoClusters;
  for (ClusterId c = 0; c < m; ++c) {
    if (instance.clusterSize(c) == 0) return Status::kEmptyCluster;
  }
  n_ = n;
  m_ = m;

  // Internal ids sorted by cluster, so that a cluster's vertices are contiguous (cache-friendly
  // cluster-to-cluster blocks in the DP and the insertion scans).
  std::fill(cstart_.begin(), cstart_.begin() + m_ + 1, 0);
  for (VertexId v = 0; v < n_; ++v) ++cstart_[static_cast<std::size_t>(instance.clusterOf(v)) + 1];
  for (std::int32_t c = 0; c < m_; ++c) cstart_[static_cast<std::size_t>(c) + 1] += cstart_[static_cast<std::size_t>(c)];
  std::copy(cstart_.begin(), cstart_.begin() + m_, tmp_.begin());
  for (VertexId v = 0; v < n_; ++v) {
    const ClusterId c = instance.clusterOf(v);
    const std::int32_t k = tmp_[static_cast<std::size_t>(c)]++;
    ext_[static_cast<std::size_t>(k)] = v;
    int_[static_cast<std::size_t>(v)] = k;
    cl_[static_cast<std::size_t>(k)] = c;
  }

  // One pass over the instance's matrix: copy in cluster order (infinite costs are replaced by a
  // penalty below, once the largest finite cost is known: any tour with an infinite edge must
  // cost more than any tour without one) and, for a symmetric instance (the instance keeps
  // count, O(1)), the nearest-cluster candidate lists from the rows just copied.
  symmetric_ = instance.isSymmetric();
  k_ = std::max(0, std::min(std::max(config_.neighbour_clusters, 1), m_ - 1));
  const bool fused = symmetric_ && k_ > 0;
  double max_finite = 0.0;
  bool any_infinite = false;
  for (std::int32_t ca = 0; ca < m_; ++ca) {
    if (fused) std::fill(cdist_.begin(), cdist_.begin() + m_, kHuge);
    for (std::int32_t a = clusterBegin(ca); a < clusterEnd(ca); ++a) {
      // Stream the instance's row into a contiguous buffer first (sequential reads the prefetcher
      // follows), then gather from it in cluster order while it is in L1.
      const Cost* src = instance.costRow(ext_[static_cast<std::size_t>(a)]);
      std::copy(src, src + n_, row_buf_.begin());
      const double* row = row_buf_.data();
      double* out = d_.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(n_);
      for (std::int32_t b = 0; b < n_; ++b) {
        const Cost c = row[ext_[static_cast<std::size_t>(b)]];
        out[b] = c;
        const bool inf = c == kInfiniteCost;
        any_infinite = any_infinite || inf;
        max_finite = inf ? max_finite : std::max(max_finite, c);
      }
      out[a] = 0.0;
      if (fused) {
        // Vertices are sorted by cluster: a segmented minimum per cluster, no scatter.
        for (std::int32_t cb = 0; cb < m_; ++cb) {
          double lo = cdist_[static_cast<std::size_t>(cb)];
          for (std::int32_t b = clusterBegin(cb); b < clusterEnd(cb); ++b) lo = std::min(lo, out[b]);
          cdist_[static_cast<std::size_t>(cb)] = lo;
        }
      }
    }
    if (fused) selectNeighbours(ca);
  }
  penalty_ = std::max((max_finite + 1.0) * static_cast<double>(m_ + 2), 1.0);
  eps_ = 1e-9 * std::max(max_finite, 1e-3);
  if (any_infinite) {
    for (std::size_t i = 0; i < static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_); ++i) {
      if (d_[i] == kInfiniteCost) d_[i] = penalty_;
    }
    if (m_ > 1) {
      const Status reach = instance.validate();
      if (reach != Status::kOk) return reach;
    }
  }
  if (!fused) buildNeighbours();
  smallest_cluster_ = 0;
  for (std::int32_t c = 1; c < m_; ++c) {
    if (clusterEnd(c) - clusterBegin(c) < clusterEnd(smallest_cluster_) - clusterBegin(smallest_cluster_)) smallest_cluster_ = c;
  }
  start_cluster_ = instance.startVertex() == kNoVertex ? kNoCluster : instance.clusterOf(instance.startVertex());
  instance_ = &instance;
  iterations_ = 0;
  since_best_ = 0;
  since_restart_ = 0;
  len_ = 0;
  q_head_ = 0;
  q_size_ = 0;
  std::fill(queued_.begin(), queued_.begin() + m_, 0);
  return Status::kOk;
}

void Solver::buildNeighbours() {
  // Asymmetric instances: the distance between two clusters is the cheapest edge either way.
  if (k_ == 0) return;
  for (std::int32_t a = 0; a < m_; ++a) {
    std::fill(cdist_.begin(), cdist_.begin() + m_, kHuge);
    for (std::int32_t u = clusterBegin(a); u < clusterEnd(a); ++u) {
      const double* row = d_.data() + static_cast<std::size_t>(u) * static_cast<std::size_t>(n_);
      for (std::int32_t v = 0; v < n_; ++v) {
        double x = row[v];
        if (!symmetric_) x = std::min(x, d(v, u));
        double& slot = cdist_[static_cast<std::size_t>(cl_[static_cast<std::size_t>(v)])];
        slot = std::min(slot, x);
      }
    }
    selectNeighbours(a);
  }
}

void Solver::selectNeighbours(std::int32_t a) {
  // The k_ clusters nearest to a by cdist_ (ties by id), nearest first.
  std::int32_t count = 0;
  for (std::int32_t b = 0; b < m_; ++b) {
    if (b != a) tmp_[static_cast<std::size_t>(count++)] = b;
  }
  auto closer = [this](std::int32_t x, std::int32_t y) {
    const double dx = cdist_[static_cast<std::size_t>(x)], dy = cdist_[static_cast<std::size_t>(y)];
    return dx < dy || (dx == dy && x < y);
  };
  std::nth_element(tmp_.begin(), tmp_.begin() + (k_ - 1), tmp_.begin() + count, closer);
  std::sort(tmp_.begin(), tmp_.begin() + k_, closer);
  std::copy(tmp_.begin(), tmp_.begin() + k_, nbr_.begin() + static_cast<std::ptrdiff_t>(a) * k_);
}

double Solver::recomputeCost() const {
  if (len_ < 2) return 0.0;
  double total = 0.0;
  for (std::int32_t p = 0; p < len_; ++p) total += d(vAt(p), vAt(p + 1));
  return total;
}

void Solver::recomputePrefix() {
  if (symmetric_) return;
  fwd_[0] = 0.0;
  bwd_[0] = 0.0;
  for (std::int32_t p = 0; p < len_; ++p) {
    const std::int32_t a = vAt(p), b = vAt(p + 1);
    fwd_[static_cast<std::size_t>(p) + 1] = fwd_[static_cast<std::size_t>(p)] + d(a, b);
    bwd_[static_cast<std::size_t>(p) + 1] = bwd_[static_cast<std::size_t>(p)] + d(b, a);
  }
}

void Solver::rebuildPositions() {
  std::fill(pos_.begin(), pos_.begin() + m_, -1);
  for (std::int32_t p = 0; p < len_; ++p) pos_[static_cast<std::size_t>(order_[static_cast<std::size_t>(p)])] = p;
}

void Solver::removeAt(std::int32_t p) {
  const std::int32_t c = order_[static_cast<std::size_t>(p)];
  for (std::int32_t i = p; i + 1 < len_; ++i) {
    const std::int32_t x = order_[static_cast<std::size_t>(i) + 1];
    order_[static_cast<std::size_t>(i)] = x;
    pos_[static_cast<std::size_t>(x)] = i;
  }
  --len_;
  pos_[static_cast<std::size_t>(c)] = -1;
}

void Solver::insertAfter(std::int32_t p, std::int32_t c) {
  const std::int32_t at = len_ == 0 ? 0 : p + 1;
  for (std::int32_t i = len_; i > at; --i) {
    const std::int32_t x = order_[static_cast<std::size_t>(i) - 1];
    order_[static_cast<std::size_t>(i)] = x;
    pos_[static_cast<std::size_t>(x)] = i;
  }
  order_[static_cast<std::size_t>(at)] = c;
  pos_[static_cast<std::size_t>(c)] = at;
  ++len_;
}

double Solver::insertionAt(std::int32_t c, std::int32_t u, std::int32_t w, std::int32_t& vertex) {
  const std::int32_t b = clusterBegin(c), e = clusterEnd(c);
  const double base = d(u, w);
  const double* row_u = d_.data() + static_cast<std::size_t>(u) * static_cast<std::size_t>(n_);
  double best = kHuge;
  if (symmetric_) {
    // d(y, w) == d(w, y): read both from contiguous rows.
    const double* row_w = d_.data() + static_cast<std::size_t>(w) * static_cast<std::size_t>(n_);
    for (std::int32_t y = b; y < e; ++y) {
      const double v = row_u[y] + row_w[y] - base;
      if (v < best) {
        best = v;
        vertex = y;
      }
    }
  } else {
    for (std::int32_t y = b; y < e; ++y) {
      const double v = row_u[y] + d(y, w) - base;
      if (v < best) {
        best = v;
        vertex = y;
      }
    }
  }
  meter_.add(static_cast<std::uint64_t>(e - b) + 1);
  return best;
}

double Solver::bestInsertion(std::int32_t c, bool limited, std::int32_t& after, std::int32_t& vertex) {
  double best = kHuge;
  after = 0;
  vertex = clusterBegin(c);
  if (len_ == 0) return 0.0;
  if (limited) {
    const std::int32_t* nb = neighbours(c);
    for (std::int32_t i = 0; i < k_; ++i) {
      const std::int32_t q = pos_[static_cast<std::size_t>(nb[i])];
      if (q < 0) continue;
      for (std::int32_t g = q - 1; g <= q; ++g) {
        std::int32_t y = 0;
        const double v = insertionAt(c, vAt(g), vAt(g + 1), y);
        if (v < best) {
          best = v;
          after = wrap(g);
          vertex = y;
        }
      }
    }
    if (best < kHuge) return best;
  }
  for (std::int32_t g = 0; g < len_; ++g) {
    std::int32_t y = 0;
    const double v = insertionAt(c, vAt(g), vAt(g + 1), y);
    if (v < best) {
      best = v;
      after = g;
      vertex = y;
    }
  }
  return best;
}

void Solver::push(std::int32_t c) {
  if (queued_[static_cast<std::size_t>(c)] != 0) return;
  queued_[static_cast<std::size_t>(c)] = 1;
  queue_[static_cast<std::size_t>((q_head_ + q_size_) % m_)] = c;
  ++q_size_;
}

void Solver::pushAround(std::int32_t p) {
  push(order_[static_cast<std::size_t>(wrap(p - 1))]);
  push(order_[static_cast<std::size_t>(wrap(p))]);
  push(order_[static_cast<std::size_t>(wrap(p + 1))]);
}

void Solver::buildTour() {
  // Cheapest insertion of the clusters in a random order, then exact vertex choice (CO).
  len_ = 0;
  std::fill(pos_.begin(), pos_.begin() + m_, -1);
  for (std::int32_t c = 0; c < m_; ++c) removed_[static_cast<std::size_t>(c)] = c;
  for (std::int32_t i = m_ - 1; i > 0; --i) std::swap(removed_[static_cast<std::size_t>(i)], removed_[static_cast<std::size_t>(rng_.below(i + 1))]);
  if (start_cluster_ != kNoCluster) {
    for (std::int32_t i = 0; i < m_; ++i) {
      if (removed_[static_cast<std::size_t>(i)] == start_cluster_) std::swap(removed_[0], removed_[static_cast<std::size_t>(i)]);
    }
  }
  for (std::int32_t i = 0; i < m_; ++i) {
    const std::int32_t c = removed_[static_cast<std::size_t>(i)];
    std::int32_t after = 0, vertex = clusterBegin(c);
    if (len_ > 0) bestInsertion(c, len_ > 2 * k_, after, vertex);
    insertAfter(after, c);
    choice_[static_cast<std::size_t>(c)] = vertex;
  }
  cost_ = recomputeCost();
  recomputePrefix();
  clusterOptimise();
  for (std::int32_t c = 0; c < m_; ++c) push(c);
}

void Solver::construct() {
  buildTour();
  std::copy(order_.begin(), order_.begin() + m_, acc_order_.begin());
  std::copy(choice_.begin(), choice_.begin() + m_, acc_choice_.begin());
  acc_cost_ = cost_;
  saveBest();
  has_tour_ = true;
}

double Solver::segmentForward(std::int32_t s, std::int32_t e) const {
  s = wrap(s);
  e = wrap(e);
  if (s <= e) return fwd_[static_cast<std::size_t>(e)] - fwd_[static_cast<std::size_t>(s)];
  return fwd_[static_cast<std::size_t>(len_)] - fwd_[static_cast<std::size_t>(s)] + fwd_[static_cast<std::size_t>(e)];
}

double Solver::segmentBackward(std::int32_t s, std::int32_t e) const {
  s = wrap(s);
  e = wrap(e);
  if (s <= e) return bwd_[static_cast<std::size_t>(e)] - bwd_[static_cast<std::size_t>(s)];
  return bwd_[static_cast<std::size_t>(len_)] - bwd_[static_cast<std::size_t>(s)] + bwd_[static_cast<std::size_t>(e)];
}

bool Solver::tryReinsert(std::int32_t c) {
  if (len_ < 3) return false;
  const std::int32_t p = pos_[static_cast<std::size_t>(c)];
  const std::int32_t a = vAt(p - 1), x = choice_[static_cast<std::size_t>(c)], b = vAt(p + 1);
  const double gain = d(a, x) + d(x, b) - d(a, b);
  double best = gain - eps_;
  std::int32_t best_after_cluster = -1, best_vertex = -1;
  auto consider = [&](std::int32_t gu, std::int32_t gw) {
    std::int32_t y = 0;
    const double v = insertionAt(c, vAt(gu), vAt(gw), y);
    if (v < best) {
      best = v;
      best_after_cluster = order_[static_cast<std::size_t>(wrap(gu))];
      best_vertex = y;
    }
  };
  consider(p - 1, p + 1);
  const std::int32_t* nb = neighbours(c);
  for (std::int32_t i = 0; i < k_; ++i) {
    const std::int32_t q = pos_[static_cast<std::size_t>(nb[i])];
    std::int32_t nq = wrap(q + 1);
    if (nq == p) nq = wrap(p + 1);
    if (nq != wrap(p + 1) || q != wrap(p - 1)) consider(q, nq);
    std::int32_t pq = wrap(q - 1);
    if (pq == p) pq = wrap(p - 1);
    if (q != wrap(p + 1)) consider(pq, q);
  }
  if (best_vertex < 0) return false;
  const double delta = best - gain;
  push(c);
  pushAround(p);
  removeAt(p);
  insertAfter(pos_[static_cast<std::size_t>(best_after_cluster)], c);
  choice_[static_cast<std::size_t>(c)] = best_vertex;
  pushAround(pos_[static_cast<std::size_t>(c)]);
  cost_ += delta;
  recomputePrefix();
  return true;
}

double Solver::twoOptDelta(std::int32_t s, std::int32_t len) const {
  const std::int32_t e = s + len - 1;
  const std::int32_t a = vAt(s - 1), b = vAt(s), c = vAt(e), dd = vAt(e + 1);
  double delta = d(a, c) + d(b, dd) - d(a, b) - d(c, dd);
  if (!symmetric_) delta += segmentBackward(s, e) - segmentForward(s, e);
  return delta;
}

void Solver::applyReverse(std::int32_t s, std::int32_t len) {
  if (symmetric_ && len > len_ / 2) {
    s = s + len;
    len = len_ - len;
  }
  std::int32_t i = wrap(wrap(s)), j = wrap(wrap(s + len - 1));
  for (std::int32_t t = 0; t < len / 2; ++t) {
    const std::int32_t ci = order_[static_cast<std::size_t>(i)], cj = order_[static_cast<std::size_t>(j)];
    order_[static_cast<std::size_t>(i)] = cj;
    order_[static_cast<std::size_t>(j)] = ci;
    pos_[static_cast<std::size_t>(cj)] = i;
    pos_[static_cast<std::size_t>(ci)] = j;
    i = wrap(i + 1);
    j = wrap(j - 1);
  }
}

bool Solver::tryTwoOpt(std::int32_t c) {
  if (len_ < 4) return false;
  const std::int32_t p = pos_[static_cast<std::size_t>(c)];
  double best = -eps_;
  std::int32_t best_s = -1, best_len = 0;
  const std::int32_t* nb = neighbours(c);
  for (std::int32_t i = 0; i < k_; ++i) {
    const std::int32_t q = pos_[static_cast<std::size_t>(nb[i])];
    // New edge c -> e: reverse succ(c) .. e.
    std::int32_t len = wrap(q - p - 1 + len_) + 1;
    if (len >= 2 && len <= len_ - 1) {
      const double v = twoOptDelta(p + 1, len);
      if (v < best) {
        best = v;
        best_s = wrap(p + 1);
        best_len = len;
      }
    }
    // New edge e -> c: reverse e .. pred(c).
    len = wrap(p - 1 - q + len_) + 1;
    if (len >= 2 && len <= len_ - 1) {
      const double v = twoOptDelta(q, len);
      if (v < best) {
        best = v;
        best_s = q;
        best_len = len;
      }
    }
  }
  meter_.add(static_cast<std::uint64_t>(k_) * 8);
  if (best_s < 0) return false;
  pushAround(best_s);
  pushAround(best_s + best_len - 1);
  applyReverse(best_s, best_len);
  cost_ += best;
  recomputePrefix();
  return true;
}

bool Solver::tryOrOpt(std::int32_t c) {
  if (len_ < 6) return false;
  const std::int32_t p = pos_[static_cast<std::size_t>(c)];
  double best = -eps_;
  std::int32_t best_seg = 0, best_after_cluster = -1;
  bool best_rev = false;
  for (std::int32_t seg = 2; seg <= 3; ++seg) {
    const std::int32_t e = p + seg - 1;
    const std::int32_t a = vAt(p - 1), f = vAt(p), l = vAt(e), b = vAt(e + 1);
    const double gain = d(a, f) + d(l, b) - d(a, b);
    const double rev_extra = symmetric_ ? 0.0 : segmentBackward(p, e) - segmentForward(p, e);
    for (std::int32_t end = 0; end < 2; ++end) {
      const std::int32_t* nb = neighbours(order_[static_cast<std::size_t>(wrap(end == 0 ? p : e))]);
      for (std::int32_t i = 0; i < k_; ++i) {
        const std::int32_t q = pos_[static_cast<std::size_t>(nb[i])];
        for (std::int32_t g = q - 1; g <= q; ++g) {
          // Gap g -> g+1 must lie outside the segment and not be the segment's own place.
          std::int32_t rel = g - p + 1;
          rel = rel < 0 ? rel + len_ : (rel >= len_ ? rel - len_ : rel);
          if (rel <= seg) continue;
          const std::int32_t u = vAt(g), w = vAt(g + 1);
          const double base = d(u, w);
          const double fwd = d(u, f) + d(l, w) - base - gain;
          const double rev = d(u, l) + d(f, w) - base - gain + rev_extra;
          if (fwd < best) {
            best = fwd;
            best_seg = seg;
            best_after_cluster = order_[static_cast<std::size_t>(wrap(g))];
            best_rev = false;
          }
          if (rev < best) {
            best = rev;
            best_seg = seg;
            best_after_cluster = order_[static_cast<std::size_t>(wrap(g))];
            best_rev = true;
          }
        }
      }
    }
  }
  meter_.add(static_cast<std::uint64_t>(k_) * 24);
  if (best_after_cluster < 0) return false;
  std::int32_t seg_clusters[3];
  for (std::int32_t t = 0; t < best_seg; ++t) seg_clusters[t] = order_[static_cast<std::size_t>(wrap(p + t))];
  pushAround(p - 1);
  pushAround(p + best_seg);
  for (std::int32_t t = 0; t < best_seg; ++t) removeAt(pos_[static_cast<std::size_t>(seg_clusters[t])]);
  std::int32_t prev = best_after_cluster;
  for (std::int32_t t = 0; t < best_seg; ++t) {
    const std::int32_t cc = seg_clusters[best_rev ? best_seg - 1 - t : t];
    insertAfter(pos_[static_cast<std::size_t>(prev)], cc);
    prev = cc;
  }
  pushAround(pos_[static_cast<std::size_t>(best_after_cluster)]);
  pushAround(pos_[static_cast<std::size_t>(prev)] + 1);
  cost_ += best;
  recomputePrefix();
  return true;
}

void Solver::exchangeSegments(std::int32_t s0, std::int32_t lb, std::int32_t lc) {
  // Positions s0 .. s0+lb-1 (B) and the lc after them (C) become C then B.
  for (std::int32_t t = 0; t < lb + lc; ++t) tmp_[static_cast<std::size_t>(t)] = order_[static_cast<std::size_t>(wrap(s0 + t))];
  std::int32_t w = 0;
  for (std::int32_t t = 0; t < lc; ++t) order_[static_cast<std::size_t>(wrap(s0 + w++))] = tmp_[static_cast<std::size_t>(lb + t)];
  for (std::int32_t t = 0; t < lb; ++t) order_[static_cast<std::size_t>(wrap(s0 + w++))] = tmp_[static_cast<std::size_t>(t)];
  for (std::int32_t t = 0; t < lb + lc; ++t) pos_[static_cast<std::size_t>(order_[static_cast<std::size_t>(wrap(s0 + t))])] = wrap(s0 + t);
}

bool Solver::clusterOptimise() {
  if (len_ != m_ || len_ < 2) return false;
  const std::int32_t p0 = pos_[static_cast<std::size_t>(smallest_cluster_)];
  const std::int32_t c0 = order_[static_cast<std::size_t>(p0)];
  double best_total = kHuge;
  for (std::int32_t f = clusterBegin(c0); f < clusterEnd(c0); ++f) {
    const std::int32_t c1 = order_[static_cast<std::size_t>(wrap(p0 + 1))];
    const double* row_f = d_.data() + static_cast<std::size_t>(f) * static_cast<std::size_t>(n_);
    for (std::int32_t y = clusterBegin(c1); y < clusterEnd(c1); ++y) {
      dp_[static_cast<std::size_t>(y)] = row_f[y];
      pred_[static_cast<std::size_t>(y)] = f;
    }
    std::int32_t prev = c1;
    for (std::int32_t t = 2; t < len_; ++t) {
      const std::int32_t ct = order_[static_cast<std::size_t>(wrap(p0 + t))];
      const std::int32_t yb = clusterBegin(ct), ye = clusterEnd(ct);
      for (std::int32_t y = yb; y < ye; ++y) dp_[static_cast<std::size_t>(y)] = kHuge;
      for (std::int32_t x = clusterBegin(prev); x < clusterEnd(prev); ++x) {
        const double base = dp_[static_cast<std::size_t>(x)];
        const double* row = d_.data() + static_cast<std::size_t>(x) * static_cast<std::size_t>(n_);
        for (std::int32_t y = yb; y < ye; ++y) {
          const double v = base + row[y];
          if (v < dp_[static_cast<std::size_t>(y)]) {
            dp_[static_cast<std::size_t>(y)] = v;
            pred_[static_cast<std::size_t>(y)] = x;
          }
        }
      }
      meter_.add(static_cast<std::uint64_t>((ye - yb) * (clusterEnd(prev) - clusterBegin(prev))));
      prev = ct;
    }
    std::int32_t best_last = -1;
    double total = kHuge;
    for (std::int32_t y = clusterBegin(prev); y < clusterEnd(prev); ++y) {
      const double v = dp_[static_cast<std::size_t>(y)] + d(y, f);
      if (v < total) {
        total = v;
        best_last = y;
      }
    }
    if (total < best_total) {
      best_total = total;
      std::int32_t y = best_last;
      for (std::int32_t t = len_ - 1; t >= 1; --t) {
        co_choice_[static_cast<std::size_t>(order_[static_cast<std::size_t>(wrap(p0 + t))])] = y;
        y = pred_[static_cast<std::size_t>(y)];
      }
      co_choice_[static_cast<std::size_t>(c0)] = f;
    }
  }
  if (!(best_total < cost_ - eps_)) return false;
  for (std::int32_t c = 0; c < m_; ++c) {
    if (co_choice_[static_cast<std::size_t>(c)] != choice_[static_cast<std::size_t>(c)]) {
      choice_[static_cast<std::size_t>(c)] = co_choice_[static_cast<std::size_t>(c)];
      pushAround(pos_[static_cast<std::size_t>(c)]);
    }
  }
  cost_ = recomputeCost();
  recomputePrefix();
  return true;
}

void Solver::localSearch() {
  for (;;) {
    while (q_size_ > 0) {
      if (shouldStop()) return;
      const std::int32_t c = queue_[static_cast<std::size_t>(q_head_)];
      q_head_ = (q_head_ + 1) % m_;
      --q_size_;
      queued_[static_cast<std::size_t>(c)] = 0;
      if (tryReinsert(c)) continue;
      if (tryTwoOpt(c)) continue;
      if (config_.or_opt) tryOrOpt(c);
    }
    if (shouldStop()) return;
    if (!clusterOptimise()) return;
  }
}

void Solver::perturb() {
  // A segment exchange with probability double_bridge, else one of the three removals.
  if (config_.double_bridge > 0.0 && len_ >= 8 && rng_.unit() < config_.double_bridge) {
    doubleBridge();
    return;
  }
  removeClusters(rng_.below(3));
}

void Solver::removeClusters(std::int32_t kind) {
  const std::int32_t max_remove =
      std::max(2, std::min(config_.max_removal, static_cast<std::int32_t>(config_.removal_fraction * m_)));
  const std::int32_t r = std::min(m_ - 1, 1 + rng_.below(max_remove));
  std::int32_t count = 0;
  if (kind == 0) {
    // Random clusters.
    while (count < r) {
      const std::int32_t c = rng_.below(m_);
      if (pos_[static_cast<std::size_t>(c)] < 0) continue;
      pos_[static_cast<std::size_t>(c)] = -1;
      removed_[static_cast<std::size_t>(count++)] = c;
    }
  } else if (kind == 1) {
    // A segment of the tour.
    const std::int32_t s = rng_.below(len_);
    for (std::int32_t t = 0; t < r; ++t) {
      const std::int32_t c = order_[static_cast<std::size_t>(wrap(s + t))];
      pos_[static_cast<std::size_t>(c)] = -1;
      removed_[static_cast<std::size_t>(count++)] = c;
    }
  } else {
    // Related clusters: grow a set of near neighbours around a random cluster.
    const std::int32_t seed = rng_.below(m_);
    pos_[static_cast<std::size_t>(seed)] = -1;
    removed_[static_cast<std::size_t>(count++)] = seed;
    std::int32_t guard = 0;
    while (count < r && guard++ < 8 * r) {
      const std::int32_t from = removed_[static_cast<std::size_t>(rng_.below(count))];
      const std::int32_t c = k_ > 0 ? neighbours(from)[rng_.below(k_)] : rng_.below(m_);
      if (pos_[static_cast<std::size_t>(c)] < 0) continue;
      pos_[static_cast<std::size_t>(c)] = -1;
      removed_[static_cast<std::size_t>(count++)] = c;
    }
  }
  // Compact the tour.
  std::int32_t w = 0;
  for (std::int32_t p = 0; p < len_; ++p) {
    const std::int32_t c = order_[static_cast<std::size_t>(p)];
    if (pos_[static_cast<std::size_t>(c)] >= 0) order_[static_cast<std::size_t>(w++)] = c;
  }
  len_ = w;
  rebuildPositions();
  meter_.add(static_cast<std::uint64_t>(m_));
  for (std::int32_t i = count - 1; i > 0; --i) std::swap(removed_[static_cast<std::size_t>(i)], removed_[static_cast<std::size_t>(rng_.below(i + 1))]);
  for (std::int32_t i = 0; i < count; ++i) {
    const std::int32_t c = removed_[static_cast<std::size_t>(i)];
    std::int32_t after = 0, vertex = clusterBegin(c);
    bestInsertion(c, len_ > 2 * k_, after, vertex);
    insertAfter(after, c);
    choice_[static_cast<std::size_t>(c)] = vertex;
  }
  for (std::int32_t i = 0; i < count; ++i) pushAround(pos_[static_cast<std::size_t>(removed_[static_cast<std::size_t>(i)])]);
  cost_ = recomputeCost();
  recomputePrefix();
}

void Solver::doubleBridge() {
  // Segment exchange (a double bridge): ... a | B | C | d ... becomes ... a | C | B | d ... with B
  // and C each 1..bridge_fraction * (len - 2) / 2 clusters (up to half the tour each), then the
  // local search repairs the junctions.
  const std::int32_t cap = std::max(1, static_cast<std::int32_t>(config_.bridge_fraction * ((len_ - 2) / 2)));
  const std::int32_t lb = 1 + rng_.below(cap), lc = 1 + rng_.below(cap);
  const std::int32_t s0 = rng_.below(len_);
  exchangeSegments(s0, lb, lc);
  pushAround(s0);
  pushAround(s0 + lc);
  pushAround(s0 + lb + lc);
  for (std::int32_t t = 0; t < lb + lc; t += 4) push(order_[static_cast<std::size_t>(wrap(s0 + t))]);
  meter_.add(static_cast<std::uint64_t>(lb + lc));
  cost_ = recomputeCost();
  recomputePrefix();
}

void Solver::saveBest() {
  std::copy(order_.begin(), order_.begin() + m_, best_order_.begin());
  std::copy(choice_.begin(), choice_.begin() + m_, best_choice_.begin());
  best_cost_ = cost_;
}

void Solver::exportBest() {
  std::int32_t rot = 0;
  if (start_cluster_ != kNoCluster) {
    for (std::int32_t p = 0; p < m_; ++p) {
      if (best_order_[static_cast<std::size_t>(p)] == start_cluster_) rot = p;
    }
  }
  for (std::int32_t i = 0; i < m_; ++i) {
    const std::int32_t c = best_order_[static_cast<std::size_t>((i + rot) % m_)];
    best_tour_[static_cast<std::size_t>(i)] = ext_[static_cast<std::size_t>(best_choice_[static_cast<std::size_t>(c)])];
  }
}

Cost Solver::bestCost() const {
  if (!has_tour_) return kInfiniteCost;
  return best_cost_ >= penalty_ ? kInfiniteCost : best_cost_;
}

Status Solver::warmStart(std::span<const VertexId> tour) {
  if (instance_ == nullptr) return Status::kNotLoaded;
  if (tour.size() != static_cast<std::size_t>(m_)) return Status::kInvalidTour;
  if (instance_->checkTour(tour) != Status::kOk) return Status::kInvalidTour;
  len_ = m_;
  for (std::int32_t i = 0; i < m_; ++i) {
    const std::int32_t v = int_[static_cast<std::size_t>(tour[static_cast<std::size_t>(i)])];
    order_[static_cast<std::size_t>(i)] = cl_[static_cast<std::size_t>(v)];
    choice_[static_cast<std::size_t>(cl_[static_cast<std::size_t>(v)])] = v;
  }
  rebuildPositions();
  cost_ = recomputeCost();
  recomputePrefix();
  std::copy(order_.begin(), order_.begin() + m_, acc_order_.begin());
  std::copy(choice_.begin(), choice_.begin() + m_, acc_choice_.begin());
  acc_cost_ = cost_;
  saveBest();
  exportBest();
  has_tour_ = true;
  for (std::int32_t c = 0; c < m_; ++c) push(c);
  return Status::kOk;
}

Status Solver::updateCost(VertexId from, VertexId to, Cost cost) {
  if (instance_ == nullptr) return Status::kNotLoaded;
  if (from < 0 || from >= n_ || to < 0 || to >= n_) return Status::kInvalidVertex;
  if (std::isnan(cost) || cost < 0.0) return Status::kInvalidCost;
  const std::int32_t a = int_[static_cast<std::size_t>(from)], b = int_[static_cast<std::size_t>(to)];
  if (a == b) return Status::kOk;
  if (cost != kInfiniteCost && (cost + 1.0) * static_cast<double>(m_ + 2) > penalty_) {
    // A finite edge longer than the penalty allows: raise the penalty everywhere.
    const double old = penalty_;
    penalty_ = (cost + 1.0) * static_cast<double>(m_ + 2);
    for (double& x : d_) {
      if (x == old) x = penalty_;
    }
    eps_ = std::max(eps_, 1e-9 * cost);
  }
  d_[static_cast<std::size_t>(a) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(b)] = cost == kInfiniteCost ? penalty_ : cost;
  if (d(a, b) != d(b, a)) symmetric_ = false;
  if (!has_tour_) return Status::kOk;
  // Re-cost the three tours the search keeps, in their own orders.
  auto costOf = [this](const std::vector<std::int32_t>& ord, const std::vector<std::int32_t>& ch) {
    double total = 0.0;
    for (std::int32_t p = 0; p < m_; ++p) {
      total += d(ch[static_cast<std::size_t>(ord[static_cast<std::size_t>(p)])],
                 ch[static_cast<std::size_t>(ord[static_cast<std::size_t>((p + 1) % m_)])]);
    }
    return m_ < 2 ? 0.0 : total;
  };
  best_cost_ = costOf(best_order_, best_choice_);
  acc_cost_ = costOf(acc_order_, acc_choice_);
  cost_ = recomputeCost();
  recomputePrefix();
  push(cl_[static_cast<std::size_t>(a)]);
  push(cl_[static_cast<std::size_t>(b)]);
  return Status::kOk;
}

SolveResult Solver::solve(exec::Budget& budget) {
  SolveResult result;
  if (instance_ == nullptr) {
    result.status = Status::kNotLoaded;
    return result;
  }
  meter_.begin(budget);
  const bool had_tour = has_tour_;
  const double best_at_start = best_cost_;
  if (!has_tour_) construct();
  meter_.poll();
  if (m_ >= 3) {
    localSearch();
    cost_ = recomputeCost();
    if (cost_ < best_cost_ - eps_) saveBest();
    if (cost_ < acc_cost_ - eps_) {
      std::copy(order_.begin(), order_.begin() + m_, acc_order_.begin());
      std::copy(choice_.begin(), choice_.begin() + m_, acc_choice_.begin());
      acc_cost_ = cost_;
    }
    // A tour of cost 0 cannot be improved (costs are non-negative).
    while (best_cost_ > 0.0 && !shouldStop()) {
      ++iterations_;
      if (config_.restart_after_per_cluster > 0.0 && since_restart_ > config_.restart_after_per_cluster * m_) {
        // Stuck: a fresh construction (new random insertion order) becomes the accepted tour;
        // the best tour is kept.
        since_restart_ = 0;
        buildTour();
        localSearch();
        cost_ = recomputeCost();
        if (cost_ < best_cost_ - eps_) saveBest();
        std::copy(order_.begin(), order_.begin() + m_, acc_order_.begin());
        std::copy(choice_.begin(), choice_.begin() + m_, acc_choice_.begin());
        acc_cost_ = cost_;
        while (q_size_ > 0) {
          queued_[static_cast<std::size_t>(queue_[static_cast<std::size_t>(q_head_)])] = 0;
          q_head_ = (q_head_ + 1) % m_;
          --q_size_;
        }
        continue;
      }
      perturb();
      localSearch();
      cost_ = recomputeCost();
      if (cost_ < best_cost_ - eps_) {
        saveBest();
        since_best_ = 0;
        since_restart_ = 0;
      } else {
        ++since_best_;
        ++since_restart_;
      }
      bool accept = cost_ < acc_cost_ + eps_;
      if (!accept && config_.accept_temperature > 0.0) {
        const double t = temperature();
        accept = rng_.unit() < std::exp(-(cost_ - acc_cost_) / t);
      }
      if (config_.reset_after_per_cluster > 0.0 && since_best_ > config_.reset_after_per_cluster * m_) {
        since_best_ = 0;
        accept = false;
        std::copy(best_order_.begin(), best_order_.begin() + m_, acc_order_.begin());
        std::copy(best_choice_.begin(), best_choice_.begin() + m_, acc_choice_.begin());
        acc_cost_ = best_cost_;
      }
      if (accept) {
        std::copy(order_.begin(), order_.begin() + m_, acc_order_.begin());
        std::copy(choice_.begin(), choice_.begin() + m_, acc_choice_.begin());
        acc_cost_ = cost_;
      } else {
        std::copy(acc_order_.begin(), acc_order_.begin() + m_, order_.begin());
        std::copy(acc_choice_.begin(), acc_choice_.begin() + m_, choice_.begin());
        len_ = m_;
        rebuildPositions();
        cost_ = acc_cost_;
        recomputePrefix();
      }
      // Drop the queue of a rejected or interrupted iteration.
      while (q_size_ > 0) {
        queued_[static_cast<std::size_t>(queue_[static_cast<std::size_t>(q_head_)])] = 0;
        q_head_ = (q_head_ + 1) % m_;
        --q_size_;
      }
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
