#include "core/map/semantic_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>

#include "core/map/morton.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GATSBI_MAP_SIMD_WALK 1
#include <immintrin.h>
#else
#define GATSBI_MAP_SIMD_WALK 0
#endif

namespace gatsbi::map {
namespace {

constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMinBitsetWords = 1024;  // 64 Ki voxels
constexpr std::size_t kMinBatch = 4096;
constexpr std::size_t kMinPoints = 4096;
constexpr std::int64_t kTailSteps = 4;
constexpr std::size_t kSliceUpdates = 16384;
constexpr std::int64_t kMaxBitsetPasses = 16;  // see the end-of-ray test in traceRaysInBox
// The tiled bitset: 16³-voxel tiles aligned in key space (each a subtree of the octree), bits in
// Morton order inside a tile, so that reading the tiles in Morton order gives sorted codes.
constexpr unsigned kTileShift = 4;
constexpr std::int32_t kTileVoxels = 1 << kTileShift;       // per axis
constexpr unsigned kTileBitsShift = 3 * kTileShift;         // 4096 bits, 64 words a tile
constexpr std::size_t kTileWords = (std::size_t{1} << kTileBitsShift) / 64;
constexpr std::int32_t kTiledAxisMax = 2048;                // voxels per axis of a tiled pass
// Six offset tables (x, y, z forwards and reversed) in a block of eight, 64 KiB: a power of two, so
// that the arena's buddy blocks hold it without rounding up past what the map accounts for.
constexpr std::size_t kAxisTableEntries = 8 * static_cast<std::size_t>(kTiledAxisMax);
constexpr std::size_t kMaxTiles = std::size_t{1} << 20;     // bit offsets stay below 2^32

// The end voxel of a ray, as integrateImpl packed it (keys, 16 bits each) back to indices.
inline void unpackKey(std::uint64_t packed, std::int32_t out[3]) {
  for (int a = 0; a < 3; ++a) out[a] = static_cast<std::int32_t>((packed >> (16 * a)) & 0xFFFFu) - kKeyOffset;
}

// Bit i of v moved to bit 3i: a 4-bit axis coordinate's part of a 12-bit Morton code.
constexpr std::uint32_t spreadTile(std::uint32_t v) { return (v & 1u) | ((v & 2u) << 2) | ((v & 4u) << 4) | ((v & 8u) << 6); }

float logOddsOf(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

double clampSetting(double value, double lo, double hi, double fallback, const char* name, std::string& problems) {
  if (std::isnan(value)) {
    problems += std::string(name) + ": not a number, using default\n";
    return fallback;
  }
  if (value < lo || value > hi) {
    problems += std::string(name) + ": " + std::to_string(value) + " outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]\n";
    return std::clamp(value, lo, hi);
  }
  return value;
}

std::uint64_t blockVoxels(unsigned depth) { return 1ull << (3u * (kTreeDepth - depth)); }

// The walk of one ray over integer voxel indices (Amanatides–Woo), shared by both tracers. The
// direction is normalised in float from float end points and voxel borders sit at centre ± r/2,
// as OctoMap's computeRayKeys does: both then take the same steps in near-ties. The number of
// steps is fixed by the end voxel and a used-up axis is never taken again, so the walk ends in the
// end voxel after |di|+|dj|+|dk| steps whatever the rounding: it cannot run away.
struct RayWalk {
  float lf = 0.0f;  // ray length (float, as OctoMap)
  double tmax[3], tdelta[3];
  std::int32_t rem[3], step[3];
  std::int64_t n = 0;  // steps in all
};

inline bool startRayWalk(const float end[3], const std::int32_t ev[3], const std::int32_t ov[3], const double o[3],
                         const float of[3], double r, RayWalk& w) {
  const float df[3] = {end[0] - of[0], end[1] - of[1], end[2] - of[2]};
  w.lf = static_cast<float>(std::sqrt(static_cast<double>(df[0] * df[0] + df[1] * df[1] + df[2] * df[2])));
  if (!(w.lf > 0.0f)) return false;
  w.n = 0;
  for (int a = 0; a < 3; ++a) {
    const double dir = static_cast<double>(df[a] / w.lf);
    const std::int32_t diff = ev[a] - ov[a];
    w.rem[a] = diff >= 0 ? diff : -diff;
    w.step[a] = diff > 0 ? 1 : -1;
    w.n += w.rem[a];
    if (w.rem[a] == 0 || dir == 0.0) {
      w.tmax[a] = kInf;
      w.tdelta[a] = kInf;
    } else {
      const double border = (ov[a] + 0.5) * r + static_cast<double>(static_cast<float>((diff > 0 ? 0.5 : -0.5) * r));
      w.tmax[a] = (border - o[a]) / dir;
      w.tdelta[a] = r / std::fabs(dir);
    }
  }
  // Exact geometry never gives a zero direction with a non-zero step count; guard anyway.
  for (int a = 0; a < 3; ++a) {
    if (w.rem[a] > 0 && w.tmax[a] == kInf) w.tmax[a] = 0.0;
  }
  return true;
}

// The clipped walk both tracers share: steps the ray through the voxels of [lo, hi] it crosses
// and hands each to mark(cur); a segment meets a box in one interval, so it stops on leaving.
template <class Mark>
inline void walkClipped(RayWalk& w, const std::int32_t ov[3], const std::int32_t lo[3], const std::int32_t hi[3], double length,
                        Mark&& mark) {
  std::int32_t cur[3] = {ov[0], ov[1], ov[2]};
  bool entered = false;
  for (; w.n > 0; --w.n) {
    const bool inside = cur[0] >= lo[0] && cur[0] <= hi[0] && cur[1] >= lo[1] && cur[1] <= hi[1] && cur[2] >= lo[2] && cur[2] <= hi[2];
    if (inside) {
      entered = true;
      mark(cur);
    } else if (entered) {
      break;
    }
    int a = w.tmax[0] < w.tmax[1] ? (w.tmax[0] < w.tmax[2] ? 0 : 2) : (w.tmax[1] < w.tmax[2] ? 1 : 2);
    cur[a] += w.step[a];
    w.tmax[a] = (--w.rem[a] == 0) ? kInf : w.tmax[a] + w.tdelta[a];
    if (w.n <= kTailSteps && w.n > 1 && std::min(w.tmax[0], std::min(w.tmax[1], w.tmax[2])) > length) break;
  }
}

// Whether the ray's index box (origin and end voxels) meets the box [lo, hi].
inline bool rayMeetsBox(const std::int32_t ov[3], const std::int32_t ev[3], const std::int32_t lo[3], const std::int32_t hi[3]) {
  for (int a = 0; a < 3; ++a)
    if (std::max(ov[a], ev[a]) < lo[a] || std::min(ov[a], ev[a]) > hi[a]) return false;
  return true;
}

// A ray ready for the walk over the tiled bitset: per axis a pointer into its offset table, the
// table's end for this ray, the next border crossing and the distance between crossings.
struct TiledRay {
  const std::uint32_t* q[3];
  const std::uint32_t* e[3];
  double t[3], d[3];
  std::int64_t n;
  double length;
  std::int32_t step[3];
};

// The walk of one ray from where w stands: n steps, the last kTailSteps with OctoMap's early stop.
// Few enough live values to stay in registers.
inline void walkTiled(const TiledRay& w, std::uint64_t* bits) {
  const std::uint32_t *q0 = w.q[0], *q1 = w.q[1], *q2 = w.q[2];
  const std::uint32_t *const e0 = w.e[0], *const e1 = w.e[1], *const e2 = w.e[2];
  double t0 = w.t[0], t1 = w.t[1], t2 = w.t[2];
  const double d0 = w.d[0], d1 = w.d[1], d2 = w.d[2];
  const double length = w.length;
  std::int64_t n = w.n;
  std::uint32_t b0 = *q0, b1 = *q1, b2 = *q2;
  for (; n > kTailSteps; --n) {
    const std::uint32_t bit = b0 + b1 + b2;
    bits[bit >> 6] |= 1ull << (bit & 63);
    if (t0 < t1) {
      if (t0 < t2) {
        t0 = (++q0 == e0) ? kInf : t0 + d0;
        b0 = *q0;
      } else {
        t2 = (++q2 == e2) ? kInf : t2 + d2;
        b2 = *q2;
      }
    } else if (t1 < t2) {
      t1 = (++q1 == e1) ? kInf : t1 + d1;
      b1 = *q1;
    } else {
      t2 = (++q2 == e2) ? kInf : t2 + d2;
      b2 = *q2;
    }
  }
  for (; n > 0; --n) {
    const std::uint32_t bit = *q0 + *q1 + *q2;
    bits[bit >> 6] |= 1ull << (bit & 63);
    if (t0 < t1) {
      if (t0 < t2) {
        t0 = (++q0 == e0) ? kInf : t0 + d0;
      } else {
        t2 = (++q2 == e2) ? kInf : t2 + d2;
      }
    } else if (t1 < t2) {
      t1 = (++q1 == e1) ? kInf : t1 + d1;
    } else {
      t2 = (++q2 == e2) ? kInf : t2 + d2;
    }
    // OctoMap also stops, without freeing it, in a voxel the ray leaves only after its (float)
    // length: the end point sits within rounding of a border. That can only happen at the end.
    if (n > 1 && std::min(t0, std::min(t1, t2)) > length) break;
  }
}

#if GATSBI_MAP_SIMD_WALK
bool simdWalkAvailable() {
  static const bool available = __builtin_cpu_supports("avx512f");
  return available;
}

// GCC's AVX-512 headers start some intrinsics from _mm*_undefined_*(), which its own
// -W(maybe-)uninitialized then reports at every use.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// What the set-up of a tiled walk's rays shares within a pass (see startRayWalk).
struct RaySetUp {
  std::int64_t ov[3];
  float of[3];
  double r;
  double from_border[2][3];          // voxel border minus origin, for negative [0] / positive [1] steps
  const std::uint32_t* table[2][3];  // the offset table's start at the origin, same order
};

// startRayWalk and the table pointers for eight rays at once (rays: their floats, four to a ray,
// the end first; keys: their packed end keys). The same float and double operations in the same
// order, so the same results; returns the lanes startRayWalk would accept.
__attribute__((target("avx512f"))) unsigned setUpRays8(const RaySetUp& c, const float* rays, const std::uint64_t* keys, TiledRay out[8]) {
  const __m512 lo = _mm512_loadu_ps(rays), hi = _mm512_loadu_ps(rays + 16);
  __m512d dir[3];
  __m512i diff[3];
  const __m512i k = _mm512_loadu_si512(keys);
  // df = end - origin (float); the squared length summed left to right in float, its square root
  // in double, rounded to float.
  __m256 df[3];
  for (int a = 0; a < 3; ++a) {
    const __m512i idx = _mm512_setr_epi32(a, 4 + a, 8 + a, 12 + a, 16 + a, 20 + a, 24 + a, 28 + a, 0, 0, 0, 0, 0, 0, 0, 0);
    df[a] = _mm256_sub_ps(_mm512_castps512_ps256(_mm512_permutex2var_ps(lo, idx, hi)), _mm256_set1_ps(c.of[a]));
  }
  const __m256 sq = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(df[0], df[0]), _mm256_mul_ps(df[1], df[1])), _mm256_mul_ps(df[2], df[2]));
  const __m256 lf = _mm512_cvtpd_ps(_mm512_sqrt_pd(_mm512_cvtps_pd(sq)));
  const __m512d lfd = _mm512_cvtps_pd(lf);
  const __mmask8 valid = _mm512_cmp_pd_mask(lfd, _mm512_setzero_pd(), _CMP_GT_OQ);
  __m512i n = _mm512_setzero_si512();
  __m512d tmax[3], tdelta[3];
  __mmask8 pos[3];
  __m512i rem[3];
  const __m512d inf = _mm512_set1_pd(kInf), r = _mm512_set1_pd(c.r);
  for (int a = 0; a < 3; ++a) {
    dir[a] = _mm512_cvtps_pd(_mm256_div_ps(df[a], lf));
    const __m512i ev = _mm512_sub_epi64(_mm512_and_si512(_mm512_srli_epi64(k, 16 * a), _mm512_set1_epi64(0xFFFF)), _mm512_set1_epi64(kKeyOffset));
    diff[a] = _mm512_sub_epi64(ev, _mm512_set1_epi64(c.ov[a]));
    pos[a] = _mm512_cmpgt_epi64_mask(diff[a], _mm512_setzero_si512());
    rem[a] = _mm512_abs_epi64(diff[a]);
    n = _mm512_add_epi64(n, rem[a]);
    const __mmask8 none = static_cast<__mmask8>(_mm512_cmpeq_epi64_mask(rem[a], _mm512_setzero_si512()) |
                                                _mm512_cmp_pd_mask(dir[a], _mm512_setzero_pd(), _CMP_EQ_OQ));
    const __m512d from_border = _mm512_mask_blend_pd(pos[a], _mm512_set1_pd(c.from_border[0][a]), _mm512_set1_pd(c.from_border[1][a]));
    tmax[a] = _mm512_mask_mov_pd(_mm512_div_pd(from_border, dir[a]), none, inf);
    tdelta[a] = _mm512_mask_mov_pd(_mm512_div_pd(r, _mm512_abs_pd(dir[a])), none, inf);
    // Exact geometry never gives a zero direction with a non-zero step count; guard anyway.
    const __mmask8 guard = static_cast<__mmask8>(_mm512_cmpneq_epi64_mask(rem[a], _mm512_setzero_si512()) & _mm512_cmp_pd_mask(tmax[a], inf, _CMP_EQ_OQ));
    tmax[a] = _mm512_mask_mov_pd(tmax[a], guard, _mm512_setzero_pd());
  }
  alignas(64) double tb[3][8], db[3][8], lb[8];
  alignas(64) std::int64_t rb[3][8], nb[8];
  for (int a = 0; a < 3; ++a) {
    _mm512_store_pd(tb[a], tmax[a]);
    _mm512_store_pd(db[a], tdelta[a]);
    _mm512_store_si512(reinterpret_cast<__m512i*>(rb[a]), rem[a]);
  }
  _mm512_store_pd(lb, lfd);
  _mm512_store_si512(reinterpret_cast<__m512i*>(nb), n);
  for (unsigned i = 0; i < 8; ++i) {
    TiledRay& w = out[i];
    for (int a = 0; a < 3; ++a) {
      const bool p = (pos[a] >> i) & 1u;
      w.q[a] = c.table[p ? 1 : 0][a];
      w.e[a] = w.q[a] + rb[a][i];
      w.t[a] = tb[a][i];
      w.d[a] = db[a][i];
      w.step[a] = p ? 1 : -1;
    }
    w.n = nb[i];
    w.length = lb[i];
  }
  return valid;
}

// Eight rays walked in lockstep, one per 64-bit lane of AVX-512 registers. The scalar walk's step
// choice depends on the data and mispredicts about every other step; here it is made for all lanes
// at once with mask registers: the same comparisons on the same doubles, the same additions in the
// same order, so each lane takes exactly the steps walkTiled takes. A lane's bit offset is kept as
// the three per-axis in-tile Morton parts (stepped by dilated increment / decrement) plus the sum of
// the tile parts (moved by a tile when an axis part wraps), equal to the tables' sum. The last
// kTailSteps steps carry OctoMap's early stop as walkTiled's tail loop does; a finished lane takes
// the next ray. Short rays and the last few rays are walked by walkTiled alone. The bits are set
// one lane at a time (two lanes may share a word).
template <class Next>
__attribute__((target("avx512f"))) void walkTiledLockstep(Next& next, std::uint64_t* bits, const std::int64_t tile_bits[3]) {
  constexpr std::int64_t kMinLaneSteps = 8;  // shorter rays are not worth a lane
  constexpr std::int64_t kTileMask = (std::int64_t{1} << kTileBitsShift) - 1;
  const auto nextLong = [&](TiledRay& w) {
    while (next(w)) {
      if (w.n >= kMinLaneSteps) return true;
      walkTiled(w, bits);
    }
    return false;
  };
  TiledRay lane[8];
  unsigned filled = 0;
  while (filled < 8 && nextLong(lane[filled])) ++filled;
  if (filled < 8) {
    for (unsigned i = 0; i < filled; ++i) walkTiled(lane[i], bits);
    return;
  }
  const __m512d inf = _mm512_set1_pd(kInf);
  const __m512i one = _mm512_set1_epi64(1), zero = _mm512_setzero_si512(), tail = _mm512_set1_epi64(kTailSteps);
  const __m512i M0 = _mm512_set1_epi64(0x249), M1 = _mm512_set1_epi64(0x249 << 1), M2 = _mm512_set1_epi64(0x249 << 2);
  __m512d T0 = inf, T1 = inf, T2 = inf, D0 = inf, D1 = inf, D2 = inf, LEN = inf;
  __m512i R0 = zero, R1 = zero, R2 = zero, S0 = zero, S1 = zero, S2 = zero, TILE = zero, N = zero;
  __m512i OM0 = zero, OM1 = zero, OM2 = zero, DU0 = zero, DU1 = zero, DU2 = zero, W0 = zero, W1 = zero, W2 = zero, DT0 = zero, DT1 = zero,
          DT2 = zero;
  // Puts lane[i]'s ray into lane i.
#define GATSBI_LANE_AXIS(a)                                                                                      \
  {                                                                                                              \
    const std::int64_t b = *w.q[a];                                                                              \
    const std::int64_t mk = std::int64_t{0x249} << (a), u = std::int64_t{1} << (a);                              \
    const bool neg = w.step[a] < 0;                                                                              \
    tile += b & ~kTileMask;                                                                                      \
    T##a = _mm512_mask_mov_pd(T##a, k, _mm512_set1_pd(w.t[a]));                                                 \
    D##a = _mm512_mask_mov_pd(D##a, k, _mm512_set1_pd(w.d[a]));                                                 \
    R##a = _mm512_mask_mov_epi64(R##a, k, _mm512_set1_epi64(w.e[a] - w.q[a]));                                  \
    S##a = _mm512_mask_mov_epi64(S##a, k, _mm512_set1_epi64(b & kTileMask));                                    \
    OM##a = _mm512_mask_mov_epi64(OM##a, k, _mm512_set1_epi64(neg ? 0 : ~mk));                                  \
    DU##a = _mm512_mask_mov_epi64(DU##a, k, _mm512_set1_epi64(neg ? -u : u));                                   \
    W##a = _mm512_mask_mov_epi64(W##a, k, _mm512_set1_epi64(neg ? mk : 0));                                     \
    DT##a = _mm512_mask_mov_epi64(DT##a, k, _mm512_set1_epi64(neg ? -tile_bits[a] : tile_bits[a]));             \
  }
#define GATSBI_LANE_LOAD(i)                                                 \
  {                                                                         \
    const __mmask8 k = static_cast<__mmask8>(1u << (i));                    \
    const TiledRay& w = lane[i];                                            \
    std::int64_t tile = 0;                                                  \
    GATSBI_LANE_AXIS(0)                                                     \
    GATSBI_LANE_AXIS(1)                                                     \
    GATSBI_LANE_AXIS(2)                                                     \
    TILE = _mm512_mask_mov_epi64(TILE, k, _mm512_set1_epi64(tile));         \
    N = _mm512_mask_mov_epi64(N, k, _mm512_set1_epi64(w.n));                \
    LEN = _mm512_mask_mov_pd(LEN, k, _mm512_set1_pd(w.length));             \
  }
  // One step of every lane along the axis its comparisons chose (mask s): the time and the
  // remaining count advance, an exhausted axis's time becomes infinite, and the in-tile part
  // steps by a dilated increment (or decrement), moving the tile part when it wraps.
#define GATSBI_LANE_STEP(a, s)                                                                                   \
  T##a = _mm512_mask_add_pd(T##a, s, T##a, D##a);                                                               \
  R##a = _mm512_mask_sub_epi64(R##a, s, R##a, one);                                                             \
  T##a = _mm512_mask_mov_pd(T##a, _mm512_mask_cmpeq_epi64_mask(s, R##a, zero), inf);                            \
  S##a = _mm512_mask_and_epi64(S##a, s, _mm512_add_epi64(_mm512_or_epi64(S##a, OM##a), DU##a), M##a);           \
  TILE = _mm512_mask_add_epi64(TILE, _mm512_mask_cmpeq_epi64_mask(s, S##a, W##a), TILE, DT##a);
  for (unsigned i = 0; i < 8; ++i) GATSBI_LANE_LOAD(i)
  for (;;) {
    {
      // The lanes' bits, moved to general registers directly: a vector store read back as eight
      // words does not forward from the store buffer and stalls.
      const __m512i bit = _mm512_add_epi64(TILE, _mm512_or_epi64(_mm512_or_epi64(S0, S1), S2));
      const auto set = [bits](std::uint64_t b) { bits[b >> 6] |= 1ull << (b & 63); };
      const __m128i x0 = _mm512_castsi512_si128(bit), x1 = _mm512_extracti32x4_epi32(bit, 1), x2 = _mm512_extracti32x4_epi32(bit, 2),
                    x3 = _mm512_extracti32x4_epi32(bit, 3);
      set(static_cast<std::uint64_t>(_mm_cvtsi128_si64(x0)));
      set(static_cast<std::uint64_t>(_mm_extract_epi64(x0, 1)));
      set(static_cast<std::uint64_t>(_mm_cvtsi128_si64(x1)));
      set(static_cast<std::uint64_t>(_mm_extract_epi64(x1, 1)));
      set(static_cast<std::uint64_t>(_mm_cvtsi128_si64(x2)));
      set(static_cast<std::uint64_t>(_mm_extract_epi64(x2, 1)));
      set(static_cast<std::uint64_t>(_mm_cvtsi128_si64(x3)));
      set(static_cast<std::uint64_t>(_mm_extract_epi64(x3, 1)));
    }
    // The scalar choice: t0 < t1 ? (t0 < t2 ? x : z) : (t1 < t2 ? y : z).
    const __mmask8 k01 = _mm512_cmp_pd_mask(T0, T1, _CMP_LT_OQ), k02 = _mm512_cmp_pd_mask(T0, T2, _CMP_LT_OQ),
                   k12 = _mm512_cmp_pd_mask(T1, T2, _CMP_LT_OQ);
    const __mmask8 s0 = static_cast<__mmask8>(k01 & k02), s1 = static_cast<__mmask8>(~k01 & k12);
    const __mmask8 s2 = static_cast<__mmask8>(~(s0 | s1));
    GATSBI_LANE_STEP(0, s0)
    GATSBI_LANE_STEP(1, s1)
    GATSBI_LANE_STEP(2, s2)
    // OctoMap's early stop in a ray's last kTailSteps steps: the ray's (float) length ends before
    // it leaves the voxel just entered (walkTiled's tail loop).
    const __mmask8 in_tail = static_cast<__mmask8>(_mm512_cmple_epi64_mask(N, tail) & _mm512_cmpgt_epi64_mask(N, one));
    const __mmask8 stop = _mm512_mask_cmp_pd_mask(in_tail, _mm512_min_pd(T0, _mm512_min_pd(T1, T2)), LEN, _CMP_GT_OQ);
    N = _mm512_sub_epi64(N, one);
    const __mmask8 done = static_cast<__mmask8>(stop | _mm512_cmpeq_epi64_mask(N, zero));
    if (__builtin_expect(done == 0, 1)) continue;
    // Finished lanes take the next rays.
    bool more = true;
    unsigned reloaded = 0;
    for (unsigned i = 0; i < 8; ++i) {
      if (!((done >> i) & 1u)) continue;
      if (more && nextLong(lane[i])) {
        GATSBI_LANE_LOAD(i)
        reloaded |= 1u << i;
      } else {
        more = false;
      }
    }
    if (more) continue;
    alignas(64) double tb[3][8];
    alignas(64) std::int64_t rb[3][8], nb[8];
    _mm512_store_pd(tb[0], T0);
    _mm512_store_pd(tb[1], T1);
    _mm512_store_pd(tb[2], T2);
    _mm512_store_si512(reinterpret_cast<__m512i*>(rb[0]), R0);
    _mm512_store_si512(reinterpret_cast<__m512i*>(rb[1]), R1);
    _mm512_store_si512(reinterpret_cast<__m512i*>(rb[2]), R2);
    _mm512_store_si512(reinterpret_cast<__m512i*>(nb), N);
    // No long ray left: the other lanes finish alone (at most seven rays).
    for (unsigned i = 0; i < 8; ++i) {
      TiledRay& w = lane[i];
      if ((reloaded >> i) & 1u) {
        walkTiled(w, bits);  // taken in this step, not walked yet
      } else if (!((done >> i) & 1u)) {
        for (int a = 0; a < 3; ++a) {
          w.t[a] = tb[a][i];
          w.q[a] = w.e[a] - rb[a][i];
        }
        w.n = nb[i];
        walkTiled(w, bits);
      }
    }
    return;
  }
#undef GATSBI_LANE_STEP
#undef GATSBI_LANE_LOAD
#undef GATSBI_LANE_AXIS
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

}  // namespace

std::uint64_t LabelCounts::of(Label l) const {
  switch (l) {
    case Label::kFree: return free;
    case Label::kObstacle: return obstacle;
    case Label::kInfraUninspected: return infra_uninspected;
    case Label::kInfraInspected: return infra_inspected;
    default: return 0;
  }
}

SemanticMap::SemanticMap(const MapConfig& config)
    : config_(config), segmenter_(config.segmentation), tree_(std::clamp(std::isnan(config.resolution_m) ? 1.0 : config.resolution_m,
                                                                          MapConfig::kMinResolutionM, MapConfig::kMaxResolutionM)) {
  applyConfig(config);
  allocateScratch();
}

SemanticMap::~SemanticMap() = default;

void SemanticMap::applyConfig(const MapConfig& in) {
  std::string& p = config_problems_;
  MapConfig& c = config_;
  c.resolution_m = clampSetting(in.resolution_m, MapConfig::kMinResolutionM, MapConfig::kMaxResolutionM, 1.0, "resolution_m", p);
  c.max_range_m = clampSetting(in.max_range_m, 1.0, MapConfig::kMaxRangeLimitM, 100.0, "max_range_m", p);
  c.min_range_m = clampSetting(in.min_range_m, 0.0, c.max_range_m, 0.1, "min_range_m", p);
  c.prob_hit = clampSetting(in.prob_hit, 0.5, 0.999, 0.7, "prob_hit", p);
  c.prob_miss = clampSetting(in.prob_miss, 0.001, 0.5, 0.4, "prob_miss", p);
  c.clamp_min = clampSetting(in.clamp_min, 0.001, 0.5, 0.1192, "clamp_min", p);
  c.clamp_max = clampSetting(in.clamp_max, 0.5, 0.999, 0.971, "clamp_max", p);
  c.occupancy_threshold = clampSetting(in.occupancy_threshold, c.clamp_min, c.clamp_max, 0.5, "occupancy_threshold", p);
  c.memory_mib = clampSetting(in.memory_mib, 1.0, 1 << 20, 64.0, "memory_mib", p);
  c.ray_bitset_mib = clampSetting(in.ray_bitset_mib, 0.0625, 1024.0, 4.0, "ray_bitset_mib", p);
  c.tree_reserve_mib = clampSetting(in.tree_reserve_mib, 0.0, 1 << 20, 0.0, "tree_reserve_mib", p);
  c.keep_radius_m = clampSetting(in.keep_radius_m, 0.0, 1e5, 30.0, "keep_radius_m", p);
  c.high_water = clampSetting(in.high_water, 0.1, 1.0, 0.9, "high_water", p);
  c.low_water = clampSetting(in.low_water, 0.05, c.high_water, 0.6, "low_water", p);
  if (in.pin_infrastructure_hits < 0 || in.pin_infrastructure_hits > 100) {
    p += "pin_infrastructure_hits: " + std::to_string(in.pin_infrastructure_hits) + " outside [0, 100], using 0\n";
    c.pin_infrastructure_hits = 0;
  }
  if (in.pin_obstacle_hits < 0 || in.pin_obstacle_hits > 100) {
    p += "pin_obstacle_hits: " + std::to_string(in.pin_obstacle_hits) + " outside [0, 100], using 0\n";
    c.pin_obstacle_hits = 0;
  }
  c.surface_face_band = clampSetting(in.surface_face_band, 0.0, 0.5, 0.0, "surface_face_band", p);
  c.batch_updates = std::clamp<std::size_t>(in.batch_updates, kMinBatch, std::size_t{1} << 26);
  c.max_points_per_pass = std::clamp<std::size_t>(in.max_points_per_pass, kMinPoints, std::size_t{1} << 24);
  if (in.mission_volume_enu_m && !in.mission_volume_enu_m->valid()) {
    p += "mission_volume_enu_m: invalid box, ignored\n";
    c.mission_volume_enu_m.reset();
  }
  if (segmenter_.rejectedPrisms() > 0) p += "segmentation.infrastructure_prisms: " + std::to_string(segmenter_.rejectedPrisms()) + " rejected\n";

  res_m_ = tree_.getResolution();
  inv_res_ = 1.0 / res_m_;
  tree_.setProbHit(c.prob_hit);
  tree_.setProbMiss(c.prob_miss);
  tree_.setClampingThresMin(c.clamp_min);
  tree_.setClampingThresMax(c.clamp_max);
  tree_.setOccupancyThres(c.occupancy_threshold);
  hit_log_ = logOddsOf(c.prob_hit);
  miss_log_ = logOddsOf(c.prob_miss);
  clamp_min_log_ = logOddsOf(c.clamp_min);
  clamp_max_log_ = logOddsOf(c.clamp_max);
  occ_log_ = logOddsOf(c.occupancy_threshold);
  // Just under n hits' worth, so that n hits reach it despite float rounding; above the threshold.
  const auto pinAt = [&](int hits) {
    return hits > 0 ? std::max(occ_log_ + 1e-3f, static_cast<float>(hits) * hit_log_ - 1e-3f) : std::numeric_limits<float>::infinity();
  };
  pin_log_ = pinAt(c.pin_infrastructure_hits);
  pin_obstacle_log_ = pinAt(c.pin_obstacle_hits);
  pin_first_hit_ = c.pin_infrastructure_hits == 1;
  pin_obstacle_first_hit_ = c.pin_obstacle_hits == 1;
  surface_band16_ = static_cast<int>(std::lround(c.surface_face_band * 16.0));

  if (c.mission_volume_enu_m) {
    has_mission_ = true;
    const auto lo = indexAt(c.mission_volume_enu_m->min_m.cwiseMax(Eigen::Vector3d::Constant(kMinIndex * res_m_)));
    const auto hi = indexAt(c.mission_volume_enu_m->max_m.cwiseMin(Eigen::Vector3d::Constant(kMaxIndex * res_m_)));
    if (lo && hi) {
      mission_box_ = Box{{lo->i + kKeyOffset, lo->j + kKeyOffset, lo->k + kKeyOffset}, {hi->i + kKeyOffset, hi->j + kKeyOffset, hi->k + kKeyOffset}};
    } else {
      has_mission_ = false;
    }
  }
  share_bytes_ = static_cast<std::size_t>(c.memory_mib * kMiB);
}

void SemanticMap::allocateScratch() {
  // The scratch may take at most half of the share; shrink it proportionally when the share is small.
  std::size_t bitset_words = static_cast<std::size_t>(config_.ray_bitset_mib * kMiB) / 8;
  std::size_t batch = config_.batch_updates;
  std::size_t points = config_.max_points_per_pass;
  auto tiles = [&] { return std::min(kMaxTiles, bitset_words / kTileWords); };
  auto bytes = [&] {
    return bitset_words * 8 + batch * 16 + 4096 * 4 + points * (sizeof(Ray) + 8) + kAxisTableEntries * 4 + tiles() * 8;
  };
  while (bytes() > share_bytes_ / 2 && (bitset_words > kMinBitsetWords || batch > kMinBatch || points > kMinPoints)) {
    bitset_words = std::max(kMinBitsetWords, bitset_words / 2);
    batch = std::max(kMinBatch, batch / 2);
    points = std::max(kMinPoints, points / 2);
  }
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      bits_.assign(bitset_words, 0);
      batch_.assign(batch, 0);
      sort_tmp_.assign(batch, 0);
      radix_count_.assign(4096, 0);
      rays_.assign(points, Ray{});
      endpoints_.assign(points, 0);
      axis_bits_.assign(kAxisTableEntries, 0);
      tile_order_.assign(tiles(), 0);
      break;
    } catch (const std::bad_alloc&) {
      ++counters_.alloc_failures;
      bits_ = {};
      batch_ = {};
      sort_tmp_ = {};
      radix_count_ = {};
      rays_ = {};
      endpoints_ = {};
      axis_bits_ = {};
      tile_order_ = {};
      bitset_words = kMinBitsetWords;
      batch = kMinBatch;
      points = kMinPoints;
    }
  }
  if (rays_.empty()) config_problems_ += "scratch: allocation failed, scans will be refused\n";
  config_.batch_updates = batch_.size();
  config_.max_points_per_pass = rays_.size();
  scratch_bytes_ = bits_.size() * 8 + (batch_.size() + sort_tmp_.size()) * 8 + radix_count_.size() * 4 + rays_.size() * sizeof(Ray) +
                   endpoints_.size() * 8 + axis_bits_.size() * 4 + tile_order_.size() * 8;
  tree_cap_bytes_ = share_bytes_ > scratch_bytes_ ? share_bytes_ - scratch_bytes_ : 0;
  tree_.setCapBytes(tree_cap_bytes_);
  // The pool's chunk tables come out of the tree's part too.
  scratch_bytes_ += tree_.tableBytes();
  tree_cap_bytes_ = share_bytes_ > scratch_bytes_ ? share_bytes_ - scratch_bytes_ : 0;
  tree_.setCapBytes(tree_cap_bytes_);
  if (config_.tree_reserve_mib > 0) {
    const std::size_t want = std::min(tree_cap_bytes_, static_cast<std::size_t>(config_.tree_reserve_mib * kMiB));
    if (tree_.reserve(want) + SemanticOcTree::kChunkBytes <= want) config_problems_ += "tree_reserve_mib: the heap gave less than asked\n";
  }
  noteTreeBytes();
}

void SemanticMap::setVehiclePosition(const Eigen::Vector3d& p_enu_m) {
  if (p_enu_m.allFinite()) vehicle_enu_m_ = p_enu_m;
}

// ------------------------------------------------------------------------------------------------
// Scan integration

ScanStats SemanticMap::integrateScan(const ScanInput& scan) {
  ScanStats stats;
  try {
    stats = integrateImpl(scan);
  } catch (...) {
    // Nothing in the integration allocates (the tree pool reports refusals as values); this is a
    // last line so that no exception reaches the caller.
    ++counters_.alloc_failures;
    stats.status = ScanStatus::kOutOfMemory;
  }
  ++counters_.scans;
  counters_.points += stats.points;
  counters_.rejected_nonfinite += stats.rejected_nonfinite;
  counters_.rejected_near_origin += stats.rejected_near_origin;
  counters_.beyond_max_range += stats.beyond_max_range;
  counters_.no_return += stats.no_return;
  counters_.clipped_at_boundary += stats.clipped_at_boundary;
  counters_.free_updates += stats.free_updates;
  counters_.occupied_updates += stats.occupied_updates;
  counters_.scan_splits += stats.splits;
  counters_.pool_refusals = tree_.refusedAllocations();
  if (stats.status == ScanStatus::kRejectedPose) ++counters_.scans_rejected_pose;
  if (stats.status == ScanStatus::kEmpty) ++counters_.scans_empty;
  noteTreeBytes();
  return stats;
}

ScanStats SemanticMap::integrateImpl(const ScanInput& scan) {
  ScanStats stats;
  const std::size_t n = scan.points_enu_m.size();
  stats.points = n;
  if (n == 0) {
    stats.status = ScanStatus::kEmpty;
    return stats;
  }
  const Eigen::Vector3d o = scan.origin_enu_m;
  const std::optional<VoxelIndex> ov = o.allFinite() ? indexAt(o) : std::nullopt;
  if (!ov || rays_.empty()) {
    stats.status = ScanStatus::kRejectedPose;
    return stats;
  }
  setVehiclePosition(o);
  const bool use_classes = !scan.classes.empty() && scan.classes.size() == n;
  if (!scan.classes.empty() && !use_classes) ++counters_.class_size_mismatch;

  const double lo_m = kMinIndex * res_m_, hi_m = (kMaxIndex + 1.0) * res_m_;
  const double margin_m = res_m_ * 1e-3;
  const double max_range = config_.max_range_m, min_range = config_.min_range_m;
  const std::size_t cap = rays_.size();
  const std::uint64_t dropped_before = counters_.dropped_updates_memory + counters_.dropped_updates_outside_mission;

  for (std::size_t start = 0; start < n; start += cap) {
    if (start > 0) ++stats.splits;
    const std::size_t stop = std::min(n, start + cap);
    Box bbox{{ov->i, ov->j, ov->k}, {ov->i, ov->j, ov->k}};
    std::size_t count = 0;
    const Eigen::Vector3f of = o.cast<float>();
    for (std::size_t idx = start; idx < stop; ++idx) {
      const Eigen::Vector3f& pf = scan.points_enu_m[idx];
      const Eigen::Vector3d p = pf.cast<double>();
      if (!p.allFinite()) {
        ++stats.rejected_nonfinite;
        continue;
      }
      // Range and truncation in float, as OctoMap computes them from its float points, so that
      // both cut a long return at the same place.
      const float dx = pf.x() - of.x(), dy = pf.y() - of.y(), dz = pf.z() - of.z();
      double len = std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
      const bool float_overflow = !std::isfinite(len);
      if (float_overflow) len = (p - o).norm();  // a huge but finite return: beyond range
      if (!std::isfinite(len)) {
        ++stats.rejected_nonfinite;
        continue;
      }
      if (len < min_range || len == 0.0) {
        ++stats.rejected_near_origin;
        continue;
      }
      std::uint32_t flags = kRayHit;
      Eigen::Vector3d e = p;
      if (len > max_range) {
        const float lf = static_cast<float>(len), rf = static_cast<float>(max_range);
        e = float_overflow ? Eigen::Vector3d(o + (p - o) * (max_range / len))
                           : Eigen::Vector3d(of.x() + dx / lf * rf, of.y() + dy / lf * rf, of.z() + dz / lf * rf);
        flags = 0;
        ++stats.beyond_max_range;
      } else if (use_classes && scan.classes[idx] == PointClass::kNoReturn) {
        flags = 0;  // nothing returned along it: free up to the point, nothing occupied
        ++stats.no_return;
      }
      // A ray leaving the map is cut at the map's edge (o is inside, so t < 1 exists).
      double t = 1.0;
      for (int a = 0; a < 3; ++a) {
        const double da = e[a] - o[a];
        if (e[a] >= hi_m - margin_m) t = std::min(t, (hi_m - margin_m - o[a]) / da);
        if (e[a] <= lo_m + margin_m) t = std::min(t, (lo_m + margin_m - o[a]) / da);
      }
      if (t < 1.0) {
        e = o + (e - o) * std::max(0.0, t);
        if (flags & kRayHit) ++stats.clipped_at_boundary;
        flags = 0;
      }
      if (flags & kRayHit) {
        const PointRole role = segmenter_.classify(p, use_classes ? scan.classes[idx] : PointClass::kUnknown);
        if (p.z() < config_.segmentation.ground_height_m) ++stats.ground_points;
        if (role == PointRole::kGroundDropped) flags = 0;
        if (role == PointRole::kInfrastructure) {
          flags |= kRayInfra;
          ++stats.infrastructure_points;
        }
      }
      Ray& r = rays_[count];
      r.end[0] = static_cast<float>(e.x());
      r.end[1] = static_cast<float>(e.y());
      r.end[2] = static_cast<float>(e.z());
      r.flags = flags;
      const auto ev = indexAt(Eigen::Vector3d(r.end[0], r.end[1], r.end[2]));
      if (!ev) {  // only a float rounding at the very edge can get here
        ++stats.clipped_at_boundary;
        continue;
      }
      // The end voxel's key, packed: the tiled passes read it instead of rounding again
      // (applyEndpoints, which may run after the sparse path reused this buffer, does not).
      endpoints_[count] = static_cast<std::uint64_t>(ev->i + kKeyOffset) | (static_cast<std::uint64_t>(ev->j + kKeyOffset) << 16) |
                          (static_cast<std::uint64_t>(ev->k + kKeyOffset) << 32);
      const std::int32_t evv[3] = {ev->i, ev->j, ev->k};
      for (int a = 0; a < 3; ++a) {
        bbox.lo[a] = std::min(bbox.lo[a], evv[a]);
        bbox.hi[a] = std::max(bbox.hi[a], evv[a]);
      }
      ++count;
    }
    stats.points_used += count;
    if (count > 0) integratePass(o, count, bbox, stats);
  }
  const std::uint64_t dropped_after = counters_.dropped_updates_memory + counters_.dropped_updates_outside_mission;
  stats.dropped_updates = static_cast<std::size_t>(dropped_after - dropped_before);
  if (stats.dropped_updates > 0 || stats.splits > 0) stats.status = ScanStatus::kPartial;
  return stats;
}

void SemanticMap::integratePass(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& bbox, ScanStats& stats) {
  if (integratePassTiled(origin, ray_count, bbox, stats)) return;
  // The row-major bitset: for boxes the tiled one cannot hold in few passes.
  const std::int64_t nx = bbox.hi[0] - bbox.lo[0] + 1, ny = bbox.hi[1] - bbox.lo[1] + 1, nz = bbox.hi[2] - bbox.lo[2] + 1;
  const std::int64_t row_bits = (nx + 63) / 64 * 64;
  const std::int64_t cap_bits = static_cast<std::int64_t>(bits_.size()) * 64;
  std::int64_t band_y = ny, band_z = nz;
  if (row_bits * ny * nz > cap_bits) {
    if (row_bits * ny <= cap_bits) {
      band_z = cap_bits / (row_bits * ny);
    } else {
      band_z = 1;
      band_y = std::max<std::int64_t>(1, cap_bits / row_bits);
    }
  }
  const bool clip = band_y < ny || band_z < nz;
  std::size_t batch_n = 0;
  const std::int32_t off = kKeyOffset;
  const std::int64_t passes = ((ny + band_y - 1) / band_y) * ((nz + band_z - 1) / band_z);
  if (passes > kMaxBitsetPasses) {
    // A box far larger than the bitset (long range at a fine resolution): trace every ray once and
    // de-duplicate by sorting instead. Bounded work, same result (the batch may split the scan).
    integrateSparse(origin, ray_count, stats);
    return;
  }
  for (std::int64_t z0 = 0; z0 < nz; z0 += band_z) {
    for (std::int64_t y0 = 0; y0 < ny; y0 += band_y) {
      Box sub{{bbox.lo[0], static_cast<std::int32_t>(bbox.lo[1] + y0), static_cast<std::int32_t>(bbox.lo[2] + z0)},
              {bbox.hi[0], static_cast<std::int32_t>(std::min<std::int64_t>(bbox.hi[1], bbox.lo[1] + y0 + band_y - 1)),
               static_cast<std::int32_t>(std::min<std::int64_t>(bbox.hi[2], bbox.lo[2] + z0 + band_z - 1))}};
      ++stats.passes;
      const std::int64_t sny = sub.hi[1] - sub.lo[1] + 1, snz = sub.hi[2] - sub.lo[2] + 1;
      const std::int64_t row_words = row_bits / 64;
      std::memset(bits_.data(), 0, static_cast<std::size_t>(row_words * sny * snz) * 8);
      traceRaysInBox(origin, ray_count, sub, clip);
      // Prefer occupied over free (as OctoMap does): a voxel holding an endpoint is not freed.
      for (std::size_t r = 0; r < ray_count; ++r) {
        if (!(rays_[r].flags & kRayHit)) continue;
        const auto ev = indexAt(Eigen::Vector3d(rays_[r].end[0], rays_[r].end[1], rays_[r].end[2]));
        if (!ev) continue;
        if (ev->i < sub.lo[0] || ev->i > sub.hi[0] || ev->j < sub.lo[1] || ev->j > sub.hi[1] || ev->k < sub.lo[2] || ev->k > sub.hi[2]) continue;
        const std::int64_t lin = (ev->i - sub.lo[0]) + row_bits * ((ev->j - sub.lo[1]) + sny * (ev->k - sub.lo[2]));
        bits_[static_cast<std::size_t>(lin >> 6)] &= ~(1ull << (lin & 63));
      }
      // Emit the distinct free voxels.
      for (std::int64_t z = 0; z < snz; ++z) {
        for (std::int64_t y = 0; y < sny; ++y) {
          const std::uint64_t* row = bits_.data() + (z * sny + y) * row_words;
          const std::uint32_t ky = static_cast<std::uint32_t>(sub.lo[1] + y + off), kz = static_cast<std::uint32_t>(sub.lo[2] + z + off);
          const std::uint64_t myz = (detail::spread3(ky) << 1) | (detail::spread3(kz) << 2);
          for (std::int64_t w = 0; w < row_words; ++w) {
            std::uint64_t word = row[w];
            while (word != 0) {
              const int b = __builtin_ctzll(word);
              word &= word - 1;
              const std::uint32_t kx = static_cast<std::uint32_t>(sub.lo[0] + w * 64 + b + off);
              if (mission_gate_ && !insideMission(static_cast<std::int32_t>(kx), static_cast<std::int32_t>(ky), static_cast<std::int32_t>(kz))) {
                ++counters_.dropped_updates_outside_mission;
                continue;
              }
              batch_[batch_n++] = detail::spread3(kx) | myz;
              if (batch_n == batch_.size()) flushBatch(batch_n, stats);
            }
          }
        }
      }
    }
  }
  flushBatch(batch_n, stats);

  applyEndpoints(ray_count, stats);
}

// The tiled bitset. The box is cut into 16³ tiles aligned in key space; a tile is a depth-12 subtree
// of the octree and holds its 4096 bits in Morton order (a 64-bit word is a 4³ brick). A voxel's
// bit is the sum of three per-axis offsets (tile part + spread coordinate), so the ray walk costs
// one table read per step, and the distinct voxels come out sorted by reading the tiles in Morton
// order: no sort of the free updates.
bool SemanticMap::integratePassTiled(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& bbox, ScanStats& stats) {
  if (axis_bits_.empty() || tile_order_.empty()) return false;
  std::int32_t alo[3];
  std::int64_t nt[3];
  for (int a = 0; a < 3; ++a) {
    alo[a] = bbox.lo[a] & ~(kTileVoxels - 1);  // floor to a multiple of 16 (the key offset is one too)
    nt[a] = ((static_cast<std::int64_t>(bbox.hi[a]) - alo[a]) >> kTileShift) + 1;
    if (nt[a] * kTileVoxels > kTiledAxisMax) return false;
  }
  const std::int64_t tile_cap = static_cast<std::int64_t>(std::min(tile_order_.size(), bits_.size() / kTileWords));
  std::int64_t band_ty = nt[1], band_tz = nt[2];
  if (nt[0] * nt[1] * nt[2] > tile_cap) {
    if (nt[0] * nt[1] <= tile_cap) {
      band_tz = tile_cap / (nt[0] * nt[1]);
    } else if (nt[0] <= tile_cap) {
      band_tz = 1;
      band_ty = tile_cap / nt[0];
    } else {
      return false;
    }
  }
  const std::int64_t passes = ((nt[1] + band_ty - 1) / band_ty) * ((nt[2] + band_tz - 1) / band_tz);
  if (passes > kMaxBitsetPasses) return false;
  const bool clip = passes > 1;
  const bool merge_endpoints = passes == 1;
  const std::int32_t off = kKeyOffset;
  std::uint32_t* const part[3] = {axis_bits_.data(), axis_bits_.data() + kTiledAxisMax, axis_bits_.data() + 2 * kTiledAxisMax};
  std::uint64_t* const bits = bits_.data();
  std::size_t batch_n = 0;
  for (std::int64_t tz0 = 0; tz0 < nt[2]; tz0 += band_tz) {
    for (std::int64_t ty0 = 0; ty0 < nt[1]; ty0 += band_ty) {
      const std::int64_t pt[3] = {nt[0], std::min(band_ty, nt[1] - ty0), std::min(band_tz, nt[2] - tz0)};
      Box sub{{alo[0], static_cast<std::int32_t>(alo[1] + ty0 * kTileVoxels), static_cast<std::int32_t>(alo[2] + tz0 * kTileVoxels)}, {}};
      for (int a = 0; a < 3; ++a) sub.hi[a] = static_cast<std::int32_t>(sub.lo[a] + pt[a] * kTileVoxels - 1);
      ++stats.passes;
      const std::int64_t tile_mult[3] = {1, pt[0], pt[0] * pt[1]};
      for (int a = 0; a < 3; ++a) tile_mult_[a] = tile_mult[a];
      for (int a = 0; a < 3; ++a) {
        const std::int64_t extent = pt[a] * kTileVoxels;
        std::uint32_t* const reversed = part[a] + 3 * kTiledAxisMax;  // the same offsets, last voxel first
        for (std::int64_t c = 0; c < extent; ++c) {
          part[a][c] = static_cast<std::uint32_t>((((c >> kTileShift) * tile_mult[a]) << kTileBitsShift) |
                                                  (spreadTile(static_cast<std::uint32_t>(c & (kTileVoxels - 1))) << a));
          reversed[extent - 1 - c] = part[a][c];
        }
        axis_extent_[a] = static_cast<std::int32_t>(extent);
      }
      const std::size_t tiles = static_cast<std::size_t>(pt[0] * pt[1] * pt[2]);
      std::memset(bits, 0, tiles * kTileWords * 8);
      traceRaysTiled(origin, ray_count, sub, clip);
      // Prefer occupied over free (as OctoMap does): a voxel holding an endpoint is not freed.
      for (std::size_t r = 0; r < ray_count; ++r) {
        if (!(rays_[r].flags & kRayHit)) continue;
        std::int32_t ev[3];
        unpackKey(endpoints_[r], ev);
        if (ev[0] < sub.lo[0] || ev[0] > sub.hi[0] || ev[1] < sub.lo[1] || ev[1] > sub.hi[1] || ev[2] < sub.lo[2] || ev[2] > sub.hi[2]) continue;
        const std::uint32_t bit = part[0][ev[0] - sub.lo[0]] + part[1][ev[1] - sub.lo[1]] + part[2][ev[2] - sub.lo[2]];
        bits[bit >> 6] &= ~(1ull << (bit & 63));
      }
      // Tiles in Morton order of their key-space position (a tile's code is the top 36 bits of its
      // voxels' codes), then each tile's words in order: the codes come out ascending.
      std::size_t t = 0;
      for (std::int64_t tz = 0; tz < pt[2]; ++tz) {
        for (std::int64_t ty = 0; ty < pt[1]; ++ty) {
          for (std::int64_t tx = 0; tx < pt[0]; ++tx, ++t) {
            const auto kt = [&](int a, std::int64_t c) { return static_cast<std::uint32_t>((sub.lo[a] + off + c * kTileVoxels) >> kTileShift); };
            tile_order_[t] = (detail::mortonOfKey(kt(0, tx), kt(1, ty), kt(2, tz)) << 20) | t;
          }
        }
      }
      std::sort(tile_order_.begin(), tile_order_.begin() + static_cast<std::ptrdiff_t>(tiles));
      // In a single pass the occupied endpoints join the same sorted batch (they are distinct from
      // the free voxels, whose bits were just cleared): one walk of the tree instead of two.
      const std::size_t ep_n = merge_endpoints ? collectEndpoints(ray_count, true) : 0;
      std::size_t ep_i = 0;
      const std::uint64_t* const eps = endpoints_.data();
      constexpr std::uint64_t kNoEndpoint = ~std::uint64_t{0};
      std::uint64_t next_ep = ep_n > 0 ? (eps[0] & detail::kMortonMask) : kNoEndpoint;
      // The batch is filled through locals (flushBatch takes its count by reference, which would
      // keep the count in memory in this loop).
      std::uint64_t* const batch = batch_.data();
      const std::size_t batch_cap = batch_.size();
      const auto push = [&](std::uint64_t code) {
        batch[batch_n++] = code;
        if (batch_n == batch_cap) {
          std::size_t n = batch_n;
          flushBatch(n, stats, true);
          batch_n = 0;
        }
      };
      for (std::size_t i = 0; i < tiles; ++i) {
        const std::size_t tile = static_cast<std::size_t>(tile_order_[i] & (kMaxTiles - 1));
        const std::uint64_t tile_code = (tile_order_[i] >> 20) << kTileBitsShift;
        const std::uint64_t* words = bits + tile * kTileWords;
        // Under the mission gate, a tile that is not wholly inside the mission box is checked voxel
        // by voxel (the key of a voxel is read back from its code).
        bool check = false;
        if (mission_gate_) {
          const std::uint32_t kx0 = static_cast<std::uint32_t>(sub.lo[0] + off) + static_cast<std::uint32_t>((tile % static_cast<std::size_t>(pt[0])) * kTileVoxels);
          const std::uint32_t ky0 = static_cast<std::uint32_t>(sub.lo[1] + off) + static_cast<std::uint32_t>((tile / static_cast<std::size_t>(pt[0]) % static_cast<std::size_t>(pt[1])) * kTileVoxels);
          const std::uint32_t kz0 = static_cast<std::uint32_t>(sub.lo[2] + off) + static_cast<std::uint32_t>((tile / static_cast<std::size_t>(pt[0] * pt[1])) * kTileVoxels);
          const auto k0 = [&](int a) { return static_cast<std::int32_t>(a == 0 ? kx0 : a == 1 ? ky0 : kz0); };
          for (int a = 0; a < 3; ++a) check = check || k0(a) < mission_box_.lo[a] || k0(a) + kTileVoxels - 1 > mission_box_.hi[a];
        }
        for (std::size_t w = 0; w < kTileWords; ++w) {
          std::uint64_t word = words[w];
          if (word == 0) continue;
          const std::uint64_t base = tile_code | (w << 6);
          if (!check && next_ep > (base | 63u) && batch_n + 64 <= batch_cap) {
            // The usual word: no endpoint falls among its codes and the batch has room for all.
            do {
              batch[batch_n++] = base | static_cast<std::uint64_t>(__builtin_ctzll(word));
              word &= word - 1;
            } while (word != 0);
            continue;
          }
          while (word != 0) {
            const int b = __builtin_ctzll(word);
            word &= word - 1;
            const std::uint64_t code = tile_code | (w << 6) | static_cast<std::uint64_t>(b);
            if (check) {
              std::uint32_t k[3] = {0, 0, 0};
              for (unsigned bitpos = 0; bitpos < 48; ++bitpos) k[bitpos % 3] |= static_cast<std::uint32_t>((code >> bitpos) & 1u) << (bitpos / 3);
              if (!insideMission(static_cast<std::int32_t>(k[0]), static_cast<std::int32_t>(k[1]), static_cast<std::int32_t>(k[2]))) {
                ++counters_.dropped_updates_outside_mission;
                continue;
              }
            }
            while (next_ep < code) {
              push(eps[ep_i++]);
              next_ep = ep_i < ep_n ? (eps[ep_i] & detail::kMortonMask) : kNoEndpoint;
            }
            push(code);
          }
        }
      }
      while (ep_i < ep_n) push(eps[ep_i++]);
      std::size_t n = batch_n;
      flushBatch(n, stats, true);
      batch_n = 0;
    }
  }
  if (!merge_endpoints) applyEndpoints(ray_count, stats);
  return true;
}

void SemanticMap::traceRaysTiled(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& sub, bool clip) {
  const std::uint32_t* const part[3] = {axis_bits_.data(), axis_bits_.data() + kTiledAxisMax, axis_bits_.data() + 2 * kTiledAxisMax};
  const auto ovo = indexAt(origin);
  const std::int32_t ov[3] = {ovo->i, ovo->j, ovo->k};
  const double o[3] = {origin.x(), origin.y(), origin.z()};
  const float of[3] = {static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z())};
  const double r = res_m_;
  std::uint64_t* const bits = bits_.data();

  if (!clip) {
    // Each axis walks a pointer through its offset table, always forwards (a negative step reads
    // the reversed table), and is exhausted when the pointer reaches its end.
    std::size_t ri = 0;
    const auto next = [&](TiledRay& w) {
      while (ri < ray_count) {
        const std::size_t i = ri++;
        std::int32_t ev[3];
        unpackKey(endpoints_[i], ev);
        RayWalk rw;
        if (!startRayWalk(rays_[i].end, ev, ov, o, of, r, rw)) continue;
        for (int a = 0; a < 3; ++a) {
          const std::int32_t c = ov[a] - sub.lo[a];
          w.q[a] = rw.step[a] > 0 ? part[a] + c : part[a] + 3 * kTiledAxisMax + (axis_extent_[a] - 1 - c);
          w.e[a] = w.q[a] + rw.rem[a];
          w.t[a] = rw.tmax[a];
          w.d[a] = rw.tdelta[a];
          w.step[a] = rw.step[a];
        }
        w.n = rw.n;
        w.length = rw.lf;
        return true;
      }
      return false;
    };
#if GATSBI_MAP_SIMD_WALK
    if (config_.vector_walk && simdWalkAvailable()) {
      const std::int64_t tile_bits[3] = {tile_mult_[0] << kTileBitsShift, tile_mult_[1] << kTileBitsShift, tile_mult_[2] << kTileBitsShift};
      // Rays set up eight at a time (the last few one by one).
      static_assert(sizeof(Ray) == 4 * sizeof(float), "setUpRays8 reads four floats a ray");
      RaySetUp su;
      su.r = r;
      for (int a = 0; a < 3; ++a) {
        su.ov[a] = ov[a];
        su.of[a] = of[a];
        for (int p = 0; p < 2; ++p) {
          su.from_border[p][a] = (ov[a] + 0.5) * r + static_cast<double>(static_cast<float>((p == 1 ? 0.5 : -0.5) * r)) - o[a];
        }
        const std::int32_t c = ov[a] - sub.lo[a];
        su.table[1][a] = part[a] + c;
        su.table[0][a] = part[a] + 3 * kTiledAxisMax + (axis_extent_[a] - 1 - c);
      }
      TiledRay buf[8];
      unsigned buffered = 0, at = 0, valid = 0;
      const auto next8 = [&](TiledRay& w) {
        for (;;) {
          while (at < buffered) {
            const unsigned i = at++;
            if ((valid >> i) & 1u) {
              w = buf[i];
              return true;
            }
          }
          if (ri + 8 > ray_count) return next(w);
          valid = setUpRays8(su, rays_[ri].end, endpoints_.data() + ri, buf);
          ri += 8;
          buffered = 8;
          at = 0;
        }
      };
      walkTiledLockstep(next8, bits, tile_bits);
      return;
    }
#endif
    TiledRay w;
    while (next(w)) walkTiled(w, bits);
    return;
  }
  for (std::size_t ri = 0; ri < ray_count; ++ri) {
    const Ray& ray = rays_[ri];
    std::int32_t ev[3];
    unpackKey(endpoints_[ri], ev);
    if (!rayMeetsBox(ov, ev, sub.lo, sub.hi)) continue;
    RayWalk w;
    if (!startRayWalk(ray.end, ev, ov, o, of, r, w)) continue;
    walkClipped(w, ov, sub.lo, sub.hi, w.lf, [&](const std::int32_t cur[3]) {
      const std::uint32_t bit = part[0][cur[0] - sub.lo[0]] + part[1][cur[1] - sub.lo[1]] + part[2][cur[2] - sub.lo[2]];
      bits[bit >> 6] |= 1ull << (bit & 63);
    });
  }
}

std::size_t SemanticMap::collectEndpoints(std::size_t ray_count, bool packed_keys) {
  const std::int32_t off = kKeyOffset;
  // Occupied endpoints: distinct voxels, infrastructure if any of its points is. The end keys
  // integrateImpl packed are read back unless the sparse path has reused the buffer (the codes are
  // written over the keys behind the read position).
  std::size_t m = 0;
  for (std::size_t r = 0; r < ray_count; ++r) {
    if (!(rays_[r].flags & kRayHit)) continue;
    std::int32_t kx, ky, kz;
    if (packed_keys) {
      const std::uint64_t k = endpoints_[r];
      kx = static_cast<std::int32_t>(k & 0xFFFFu);
      ky = static_cast<std::int32_t>((k >> 16) & 0xFFFFu);
      kz = static_cast<std::int32_t>((k >> 32) & 0xFFFFu);
    } else {
      const auto ev = indexAt(Eigen::Vector3d(rays_[r].end[0], rays_[r].end[1], rays_[r].end[2]));
      if (!ev) continue;
      kx = ev->i + off;
      ky = ev->j + off;
      kz = ev->k + off;
    }
    if (mission_gate_ && !insideMission(kx, ky, kz)) {
      ++counters_.dropped_updates_outside_mission;
      continue;
    }
    std::uint64_t where = 0;
    if (surface_band16_ > 0) {
      // Where in its voxel the point lies, in sixteenths per axis (the key is floor of the same
      // product), for the surface faces below.
      const std::int32_t key[3] = {kx, ky, kz};
      for (int a = 0; a < 3; ++a) {
        const double f = static_cast<double>(rays_[r].end[a]) * inv_res_ - static_cast<double>(key[a] - off);
        const auto q = static_cast<std::uint64_t>(std::clamp(static_cast<int>(f * 16.0), 0, 15));
        where |= q << (kWhereShift + 4 * a);
      }
    }
    endpoints_[m++] = detail::mortonOfKey(static_cast<std::uint32_t>(kx), static_cast<std::uint32_t>(ky), static_cast<std::uint32_t>(kz)) |
                      detail::kOccupiedFlag | ((rays_[r].flags & kRayInfra) ? detail::kInfraFlag : 0) | where;
  }
  // endpoints_ and rays_ have the same capacity; sort_tmp_ may be smaller, so sort in place in
  // pieces no larger than it and merge-free dedup needs a full sort: use std::sort when it is.
  if (m <= sort_tmp_.size()) {
    detail::radixSortCodes(endpoints_.data(), sort_tmp_.data(), radix_count_.data(), m);
  } else {
    std::sort(endpoints_.begin(), endpoints_.begin() + static_cast<std::ptrdiff_t>(m),
              [](std::uint64_t a, std::uint64_t b) { return (a & detail::kMortonMask) < (b & detail::kMortonMask); });
  }
  // One code per voxel: the flags of all its points, and the faces its surface crosses. A face is
  // crossed when this scan's points in the voxel come within the band of it and also spread along
  // its axis (by kSurfaceSpread16 sixteenths or more): a surface running on through the face, not
  // one lying flat beside it (that one is seen, and hit, where it is).
  constexpr std::uint64_t kFlags = detail::kOccupiedFlag | detail::kInfraFlag;
  std::size_t u = 0;
  for (std::size_t i = 0; i < m;) {
    const std::uint64_t code = endpoints_[i] & detail::kMortonMask;
    std::uint64_t flags = 0;
    int lo[3] = {15, 15, 15}, hi[3] = {0, 0, 0};
    std::size_t j = i;
    for (; j < m && (endpoints_[j] & detail::kMortonMask) == code; ++j) {
      flags |= endpoints_[j] & kFlags;
      if (surface_band16_ == 0) continue;
      for (int a = 0; a < 3; ++a) {
        const int q = static_cast<int>((endpoints_[j] >> (kWhereShift + 4 * a)) & 15u);
        lo[a] = std::min(lo[a], q);
        hi[a] = std::max(hi[a], q);
      }
    }
    std::uint64_t surface = 0;
    if (surface_band16_ > 0) {
      for (int a = 0; a < 3; ++a) {
        if (hi[a] - lo[a] < kSurfaceSpread16) continue;
        if (hi[a] >= 16 - surface_band16_) surface |= 1ull << (2 * a);  // Face::kPos*
        if (lo[a] < surface_band16_) surface |= 1ull << (2 * a + 1);    // Face::kNeg*
      }
    }
    endpoints_[u++] = code | flags | (surface << detail::kSurfaceShift);
    i = j;
  }
  return u;
}

void SemanticMap::applyEndpoints(std::size_t ray_count, ScanStats& stats, bool packed_keys) {
  const std::size_t u = collectEndpoints(ray_count, packed_keys);
  if (u > 0) {
    maybeReduce();
    const bool root_new = tree_.rootNode() == nullptr;
    batch_dropped_ = 0;
    SemanticNode* root = tree_.ensureRoot();
    if (root == nullptr) {
      counters_.dropped_updates_memory += u;
      return;
    }
    applySorted(root, 0, root_new, endpoints_.data(), endpoints_.data() + u);
    if (root_new && batch_dropped_ == u) tree_.deleteRoot();
    stats.occupied_updates += u - batch_dropped_;
    noteTreeBytes();
  }
}

void SemanticMap::integrateSparse(const Eigen::Vector3d& origin, std::size_t ray_count, ScanStats& stats) {
  ++stats.passes;
  // Endpoint codes, sorted, to keep endpoints out of the free set.
  std::size_t m = 0;
  for (std::size_t r = 0; r < ray_count; ++r) {
    if (!(rays_[r].flags & kRayHit)) continue;
    const auto ev = indexAt(Eigen::Vector3d(rays_[r].end[0], rays_[r].end[1], rays_[r].end[2]));
    if (ev) endpoints_[m++] = detail::mortonOfKey(static_cast<std::uint32_t>(ev->i + kKeyOffset), static_cast<std::uint32_t>(ev->j + kKeyOffset),
                                                  static_cast<std::uint32_t>(ev->k + kKeyOffset));
  }
  std::sort(endpoints_.begin(), endpoints_.begin() + static_cast<std::ptrdiff_t>(m));
  const auto* ep_end = endpoints_.data() + m;
  std::size_t n = 0;
  auto compact = [&] {
    detail::radixSortCodes(batch_.data(), sort_tmp_.data(), radix_count_.data(), n);
    std::size_t u = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (u > 0 && batch_[u - 1] == batch_[i]) continue;
      if (std::binary_search(static_cast<const std::uint64_t*>(endpoints_.data()), ep_end, batch_[i])) continue;
      batch_[u++] = batch_[i];
    }
    n = u;
  };
  const auto ovo = indexAt(origin);
  const std::int32_t ov[3] = {ovo->i, ovo->j, ovo->k};
  const float of[3] = {static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z())};
  for (std::size_t ri = 0; ri < ray_count; ++ri) {
    const Ray& ray = rays_[ri];
    std::int32_t ev[3];
    if (!axisIndex(ray.end[0], inv_res_, ev[0]) || !axisIndex(ray.end[1], inv_res_, ev[1]) || !axisIndex(ray.end[2], inv_res_, ev[2])) continue;
    float df[3] = {ray.end[0] - of[0], ray.end[1] - of[1], ray.end[2] - of[2]};
    const float lf = static_cast<float>(std::sqrt(static_cast<double>(df[0] * df[0] + df[1] * df[1] + df[2] * df[2])));
    if (!(lf > 0.0f)) continue;
    double tmax[3], tdelta[3];
    std::int32_t rem[3], step[3], cur[3] = {ov[0], ov[1], ov[2]};
    std::int64_t steps = 0;
    for (int a = 0; a < 3; ++a) {
      const double dir = static_cast<double>(df[a] / lf);
      const std::int32_t diff = ev[a] - ov[a];
      rem[a] = diff >= 0 ? diff : -diff;
      step[a] = diff > 0 ? 1 : -1;
      steps += rem[a];
      if (rem[a] == 0) {
        tmax[a] = tdelta[a] = kInf;
      } else if (dir == 0.0) {
        tmax[a] = 0.0;
        tdelta[a] = kInf;
      } else {
        tmax[a] = ((ov[a] + 0.5) * res_m_ + static_cast<double>(static_cast<float>((diff > 0 ? 0.5 : -0.5) * res_m_)) - origin[a]) / dir;
        tdelta[a] = res_m_ / std::fabs(dir);
      }
    }
    for (; steps > 0; --steps) {
      const std::uint32_t kx = static_cast<std::uint32_t>(cur[0] + kKeyOffset), ky = static_cast<std::uint32_t>(cur[1] + kKeyOffset),
                          kz = static_cast<std::uint32_t>(cur[2] + kKeyOffset);
      if (mission_gate_ && !insideMission(static_cast<std::int32_t>(kx), static_cast<std::int32_t>(ky), static_cast<std::int32_t>(kz))) {
        ++counters_.dropped_updates_outside_mission;
      } else {
        batch_[n++] = detail::mortonOfKey(kx, ky, kz);
        if (n == batch_.size()) {
          compact();
          if (n > batch_.size() / 2) {  // mostly distinct: apply now (the scan is split)
            ++stats.splits;
            flushBatch(n, stats);
          }
        }
      }
      const int a = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
      cur[a] += step[a];
      tmax[a] = (--rem[a] == 0) ? kInf : tmax[a] + tdelta[a];
      if (steps <= kTailSteps && steps > 1 && std::min(tmax[0], std::min(tmax[1], tmax[2])) > static_cast<double>(lf)) break;
    }
  }
  compact();
  flushBatch(n, stats);
  applyEndpoints(ray_count, stats, false);
}

void SemanticMap::traceRaysInBox(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& sub, bool clip) {
  const std::int64_t nx = sub.hi[0] - sub.lo[0] + 1;
  const std::int64_t row_bits = (nx + 63) / 64 * 64;
  const std::int64_t sny = sub.hi[1] - sub.lo[1] + 1;
  const std::int64_t stride[3] = {1, row_bits, row_bits * sny};
  const auto ovo = indexAt(origin);
  const std::int32_t ov[3] = {ovo->i, ovo->j, ovo->k};
  const double o[3] = {origin.x(), origin.y(), origin.z()};
  const float of[3] = {static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z())};
  const double r = res_m_;
  std::uint64_t* const bits = bits_.data();

  for (std::size_t ri = 0; ri < ray_count; ++ri) {
    const Ray& ray = rays_[ri];
    const double e[3] = {ray.end[0], ray.end[1], ray.end[2]};
    std::int32_t ev[3];
    bool ok = axisIndex(e[0], inv_res_, ev[0]) && axisIndex(e[1], inv_res_, ev[1]) && axisIndex(e[2], inv_res_, ev[2]);
    if (!ok) continue;
    if (clip && !rayMeetsBox(ov, ev, sub.lo, sub.hi)) continue;
    RayWalk w;
    if (!startRayWalk(ray.end, ev, ov, o, of, r, w)) continue;
    const float lf = w.lf;
    const double length = lf;
    double(&tmax)[3] = w.tmax;
    const double(&tdelta)[3] = w.tdelta;
    std::int32_t(&rem)[3] = w.rem;
    const std::int32_t(&step)[3] = w.step;
    std::int64_t& n = w.n;
    if (!clip) {
      std::int64_t lin = (ov[0] - sub.lo[0]) + stride[1] * (ov[1] - sub.lo[1]) + stride[2] * (ov[2] - sub.lo[2]);
      const std::int64_t s0 = step[0] * stride[0], s1 = step[1] * stride[1], s2 = step[2] * stride[2];
      double t0 = tmax[0], t1 = tmax[1], t2 = tmax[2];
      const double d0 = tdelta[0], d1 = tdelta[1], d2 = tdelta[2];
      std::int32_t r0 = rem[0], r1 = rem[1], r2 = rem[2];
      for (; n > 0; --n) {
        bits[lin >> 6] |= 1ull << (lin & 63);
        if (t0 < t1) {
          if (t0 < t2) {
            lin += s0;
            t0 = (--r0 == 0) ? kInf : t0 + d0;
          } else {
            lin += s2;
            t2 = (--r2 == 0) ? kInf : t2 + d2;
          }
        } else if (t1 < t2) {
          lin += s1;
          t1 = (--r1 == 0) ? kInf : t1 + d1;
        } else {
          lin += s2;
          t2 = (--r2 == 0) ? kInf : t2 + d2;
        }
        // OctoMap also stops, without freeing it, in a voxel the ray leaves only after its
        // (float) length: the end point sits within rounding of a border (a return on a face
        // that lies on a voxel boundary). That can only happen in the last few voxels.
        if (n <= kTailSteps && n > 1 && std::min(t0, std::min(t1, t2)) > length) break;
      }
    } else {
      walkClipped(w, ov, sub.lo, sub.hi, length, [&](const std::int32_t cur[3]) {
        const std::int64_t lin = (cur[0] - sub.lo[0]) + stride[1] * (cur[1] - sub.lo[1]) + stride[2] * (cur[2] - sub.lo[2]);
        bits[lin >> 6] |= 1ull << (lin & 63);
      });
    }
  }
}

void SemanticMap::flushBatch(std::size_t& n, ScanStats& stats, bool sorted) {
  if (n == 0) return;
  if (!sorted) detail::radixSortCodes(batch_.data(), sort_tmp_.data(), radix_count_.data(), n);
  // Applied in slices so that the memory check runs often enough near the cap; each slice is a
  // sorted run of its own.
  for (std::size_t at = 0; at < n; at += kSliceUpdates) {
    const std::size_t len = std::min(kSliceUpdates, n - at);
    maybeReduce();
    const bool root_new = tree_.rootNode() == nullptr;
    batch_dropped_ = 0;
    batch_dropped_occupied_ = 0;
    // Occupied updates ride in the batch when the pass merged the endpoints into it.
    std::size_t occupied = 0;
    for (std::size_t i = at; i < at + len; ++i) occupied += (batch_[i] & detail::kOccupiedFlag) ? 1 : 0;
    SemanticNode* root = tree_.ensureRoot();
    if (root == nullptr) {
      counters_.dropped_updates_memory += len;
      continue;
    }
    applySorted(root, 0, root_new, batch_.data() + at, batch_.data() + at + len);
    if (root_new && batch_dropped_ == len) tree_.deleteRoot();
    stats.free_updates += (len - occupied) - (batch_dropped_ - batch_dropped_occupied_);
    stats.occupied_updates += occupied - batch_dropped_occupied_;
  }
  n = 0;
  noteTreeBytes();
}

bool SemanticMap::insideMission(std::int32_t x, std::int32_t y, std::int32_t z) const {
  return x >= mission_box_.lo[0] && x <= mission_box_.hi[0] && y >= mission_box_.lo[1] && y <= mission_box_.hi[1] && z >= mission_box_.lo[2] &&
         z <= mission_box_.hi[2];
}

void SemanticMap::noteTreeBytes() {
  peak_tree_bytes_ = std::max(peak_tree_bytes_, tree_.footprintBytes());
  peak_used_tree_bytes_ = std::max(peak_used_tree_bytes_, tree_.footprintBytes() - tree_.reserveBytes());
}

// ------------------------------------------------------------------------------------------------
// The batch walk: one depth-first descent per sorted batch. Each leaf gets exactly the arithmetic of
// OctoMap's updateNode (early exit at the clamp, add, clamp); each touched inner node is pruned or
// takes the maximum of its children once, after all its updates, instead of once per update.

void SemanticMap::dropUpdates(const std::uint64_t* b, const std::uint64_t* e) {
  counters_.dropped_updates_memory += static_cast<std::uint64_t>(e - b);
  batch_dropped_ += static_cast<std::size_t>(e - b);
  for (const std::uint64_t* p = b; p != e; ++p) batch_dropped_occupied_ += (*p & detail::kOccupiedFlag) ? 1 : 0;
}

bool SemanticMap::rangeIsNoOp(const SemanticNode* node, const std::uint64_t* b, const std::uint64_t* e) const {
  const float v = node->getLogOdds();
  const std::uint8_t s = node->semantic();
  for (const std::uint64_t* p = b; p != e; ++p) {
    if (*p & detail::kOccupiedFlag) {
      if (!(v >= clamp_max_log_)) return false;
      if ((*p & detail::kInfraFlag) && !(s & SemanticNode::kInfraBit)) return false;
      if (((*p & detail::kSurfaceFlags) >> detail::kSurfaceShift) & ~static_cast<std::uint64_t>(node->surfaceFaces())) return false;
    } else {
      if (!(v <= clamp_min_log_) || s != 0 || node->surfaceFaces() != 0) return false;
    }
  }
  return true;
}

bool SemanticMap::applyLeaf(SemanticNode* node, bool just_created, std::uint64_t code, std::uint64_t voxels) {
  if (!(code & detail::kOccupiedFlag) && !just_created) {
    // The common case, a free update of a voxel that is free already: it stays free, so the
    // label counts do not move.
    const float v0 = node->getLogOdds();
    if (v0 < occ_log_) {
      float v = v0;
      if (!(v <= clamp_min_log_)) {
        v += miss_log_;
        if (v < clamp_min_log_) v = clamp_min_log_;
      }
      std::uint8_t s = node->semantic(), surface = node->surfaceFaces();
      if (v <= clamp_min_log_ && (s & SemanticNode::kFaceMask) == 0) s = 0, surface = 0;
      if (v == v0 && s == node->semantic() && surface == node->surfaceFaces() && node->flags() == 0) return false;
      node->setLogOdds(v);
      node->setSemantic(s);
      node->setSurfaceFaces(surface);
      node->setFlags(0);
      return true;
    }
  }
  const float v0 = just_created ? 0.0f : node->getLogOdds();
  const std::uint8_t s0 = just_created ? 0 : node->semantic();
  const std::uint8_t surface0 = just_created ? 0 : node->surfaceFaces();
  float v = v0;
  std::uint8_t s = s0, surface = surface0;
  if (code & detail::kOccupiedFlag) {
    surface |= static_cast<std::uint8_t>((code & detail::kSurfaceFlags) >> detail::kSurfaceShift);
    if (!(v >= clamp_max_log_)) {
      v += hit_log_;
      if (v > clamp_max_log_) v = clamp_max_log_;
    }
    if (code & detail::kInfraFlag) s |= SemanticNode::kInfraBit;
    const bool infra = (s & SemanticNode::kInfraBit) != 0;
    const float pin_at = infra ? pin_log_ : pin_obstacle_log_;
    // A pin of one hit takes any hit, whatever misses came before it: a surface that crosses only
    // a corner of the voxel lets many rays through it before one lands on it.
    if (!(s & SemanticNode::kPinnedBit) && (v >= pin_at || (infra ? pin_first_hit_ : pin_obstacle_first_hit_))) {
      s |= SemanticNode::kPinnedBit;
      if (v < pin_at) v = pin_at;
      counters_.pinned_voxels += voxels;
    }
  } else if (s & SemanticNode::kPinnedBit) {
    counters_.pinned_misses += voxels;  // surface stays: nothing changes
  } else {
    if (!(v <= clamp_min_log_)) {
      v += miss_log_;
      if (v < clamp_min_log_) v = clamp_min_log_;
    }
    // Confidently free: forget the role so that free space prunes into large blocks, except
    // what was inspected: a surface voxel that flickers (a thin surface crossing it lets some rays
    // through) must not come back uninspected when it is hit again.
    if (v <= clamp_min_log_ && (s & SemanticNode::kFaceMask) == 0) s = 0, surface = 0;
  }
  // At a clamp already (most free updates in mapped space): nothing to write, nothing to count.
  if (!just_created && v == v0 && s == s0 && surface == surface0 && node->flags() == 0) return false;
  const Label before = just_created ? Label::kUnknown : classify(node);
  node->setLogOdds(v);
  node->setSemantic(s);
  node->setSurfaceFaces(surface);
  node->setFlags(0);
  const Label after = classify(node);
  if (before != after) {
    addCounts(before, voxels, -1);
    addCounts(after, voxels, +1);
  }
  return true;
}

bool SemanticMap::finalizeInner(SemanticNode* node) {
  // One pass over the children: prune when all eight are equal leaves, else take the maximum
  // log-odds (OctoMap's inner-node rule) and the union of the infrastructure bits (a hint that
  // lets queries skip subtrees without infrastructure).
  const float v0 = node->getLogOdds();
  const std::uint8_t s0 = node->semantic(), f0 = node->flags();
  const SemanticNode* first = node->child(0);
  bool collapsible = first != nullptr && !first->hasAnyChild();
  float v = -std::numeric_limits<float>::infinity();
  std::uint8_t s = 0;
  for (unsigned i = 0; i < 8; ++i) {
    const SemanticNode* c = node->child(i);
    if (c == nullptr) {
      collapsible = false;
      continue;
    }
    if (collapsible && i > 0 && (c->hasAnyChild() || !(*c == *first))) collapsible = false;
    v = std::max(v, c->getLogOdds());
    s |= c->semantic() & SemanticNode::kInfraBit;
  }
  if (collapsible && tree_.pruneIfCollapsible(node)) return true;
  if (v != -std::numeric_limits<float>::infinity()) node->setLogOdds(v);
  node->setSemantic(s);
  node->setSurfaceFaces(0);  // read from leaves only
  node->setFlags(0);
  return node->getLogOdds() != v0 || s != s0 || f0 != 0;
}

bool SemanticMap::applySorted(SemanticNode* node, unsigned depth, bool just_created, const std::uint64_t* b, const std::uint64_t* e) {
  if (depth == kTreeDepth) {
    bool changed = false;
    for (const std::uint64_t* p = b; p != e; ++p) {
      changed = applyLeaf(node, just_created, *p, 1) || changed;
      just_created = false;
    }
    return changed;
  }
  const bool leaf = just_created || !node->hasAnyChild();
  if (leaf && static_cast<std::uint64_t>(e - b) == blockVoxels(depth)) {
    // Every voxel of this block gets the same update (codes are distinct): the eight children
    // would come out equal and be pruned again, so update the block as one leaf.
    const std::uint64_t flags = *b & ~detail::kMortonMask;
    const std::uint64_t* p = b + 1;
    while (p != e && (*p & ~detail::kMortonMask) == flags) ++p;
    if (p == e) return applyLeaf(node, just_created, *b, blockVoxels(depth));
  }
  bool changed = just_created;
  // A new node, or a pruned block split here: it was a leaf for the parent and is not any more.
  bool structural = just_created;
  if (!just_created && !node->hasAnyChild()) {
    // A pruned (or coarsened) leaf covering a block: most batches leave it as it is.
    if (rangeIsNoOp(node, b, e)) return false;
    if (!tree_.expandLeaf(node)) {
      dropUpdates(b, e);
      return false;
    }
    changed = true;
    structural = true;
  }
  // The walk is bound by memory latency: ask for every child at once (finalizeInner reads all
  // eight anyway) instead of one after the other.
  if (node->hasChildArray()) {
    for (unsigned i = 0; i < 8; ++i) __builtin_prefetch(node->child(i));
  }
  if (depth + 1 == kTreeDepth) {
    // Children are voxels: one code each (codes are distinct), no further partitioning.
    for (const std::uint64_t* p = b; p != e; ++p) {
      const unsigned c = static_cast<unsigned>(*p & 7u);
      SemanticNode* child = node->child(c);
      bool created = false;
      if (child == nullptr) {
        child = tree_.newChild(node, c);
        if (child == nullptr) {
          dropUpdates(p, p + 1);
          continue;
        }
        created = true;
      }
      changed = applyLeaf(child, created, *p, 1) || changed;
    }
    if (!changed) return false;
    return !node->hasAnyChild() || finalizeInner(node) || structural;
  }
  const bool bisect = e - b > 32;
  for (const std::uint64_t* p = b; p != e;) {
    const unsigned c = detail::childAt(*p, depth);
    const std::uint64_t* q = p + 1;
    if (bisect) {
      // The range is sorted and shares the prefix above this depth, so child c's codes are those
      // below the first code of child c + 1: a branch-free lower bound (a data-dependent branch
      // here mispredicts about every other time).
      const unsigned shift = 3u * (kTreeDepth - 1u - depth);
      const std::uint64_t limit = (((*p & detail::kMortonMask) >> shift) + 1u) << shift;
      const std::uint64_t* lo = q;
      std::size_t len = static_cast<std::size_t>(e - q);
      while (len > 1) {
        const std::size_t half = len / 2;
        lo = (lo[half - 1] & detail::kMortonMask) < limit ? lo + half : lo;
        len -= half;
      }
      q = lo + ((len == 1 && (*lo & detail::kMortonMask) < limit) ? 1 : 0);
    } else {
      while (q != e && detail::childAt(*q, depth) == c) ++q;
    }
    // The next child's node was asked for on entry; ask for its child array now, while this
    // child's subtree is walked (it is the next miss on the way down).
    if (q != e) {
      if (const SemanticNode* next = node->child(detail::childAt(*q, depth))) __builtin_prefetch(next->childArrayAddress());
    }
    SemanticNode* child = node->child(c);
    bool created = false;
    if (child == nullptr) {
      child = tree_.newChild(node, c);
      if (child == nullptr) {
        dropUpdates(p, q);
        p = q;
        continue;
      }
      created = true;
    }
    const std::size_t dropped_before = batch_dropped_;
    changed = applySorted(child, depth + 1, created, p, q) || changed;
    // A new node whose every update was refused would read as a known block: remove it. (A new
    // node may also end childless because it was pruned; then its updates were applied.)
    if (created && batch_dropped_ - dropped_before == static_cast<std::size_t>(q - p)) {
      tree_.deleteChildSubtree(node, c);
      changed = true;
    }
    p = q;
  }
  if (!changed) return false;
  return !node->hasAnyChild() || finalizeInner(node) || structural;
}

// ------------------------------------------------------------------------------------------------
// Labels and counts

void SemanticMap::addCounts(Label l, std::uint64_t voxels, std::int64_t sign) {
  std::uint64_t* c = nullptr;
  switch (l) {
    case Label::kFree: c = &counts_.free; break;
    case Label::kObstacle: c = &counts_.obstacle; break;
    case Label::kInfraUninspected: c = &counts_.infra_uninspected; break;
    case Label::kInfraInspected: c = &counts_.infra_inspected; break;
    default: return;
  }
  if (sign > 0) {
    *c += voxels;
  } else {
    *c -= std::min(*c, voxels);
  }
}

void SemanticMap::subtreeCounts(const SemanticNode* node, unsigned depth, LabelCounts& c) const {
  if (!node->hasAnyChild()) {
    const std::uint64_t v = blockVoxels(depth);
    switch (classify(node)) {
      case Label::kFree: c.free += v; break;
      case Label::kObstacle: c.obstacle += v; break;
      case Label::kInfraUninspected: c.infra_uninspected += v; break;
      case Label::kInfraInspected: c.infra_inspected += v; break;
      default: break;
    }
    return;
  }
  for (unsigned i = 0; i < 8; ++i) {
    if (const SemanticNode* ch = node->child(i)) subtreeCounts(ch, depth + 1, c);
  }
}

LabelCounts SemanticMap::recountLabels() const {
  LabelCounts c;
  if (tree_.rootNode() != nullptr) subtreeCounts(tree_.rootNode(), 0, c);
  return c;
}

MemoryStats SemanticMap::memory() const {
  MemoryStats m;
  m.share_bytes = share_bytes_;
  m.scratch_bytes = scratch_bytes_;
  m.tree_cap_bytes = tree_cap_bytes_;
  m.tree_bytes = tree_.footprintBytes();
  m.reserved_bytes = tree_.reserveBytes();
  m.peak_used_tree_bytes = std::max(peak_used_tree_bytes_, m.tree_bytes - m.reserved_bytes);
  m.live_bytes = tree_.liveBytes();
  m.peak_tree_bytes = std::max(peak_tree_bytes_, m.tree_bytes);
  m.nodes = tree_.nodeCount();
  m.child_arrays = tree_.childArrayCount();
  m.saturated = saturated_;
  return m;
}

// ------------------------------------------------------------------------------------------------
// Inspection bookkeeping

MarkResult SemanticMap::markFacesInspected(VoxelIndex v, std::uint8_t face_mask) { return setFaceBits(v, face_mask, true); }

MarkResult SemanticMap::clearFacesInspected(VoxelIndex v, std::uint8_t face_mask) { return setFaceBits(v, face_mask, false); }

MarkResult SemanticMap::setFaceBits(VoxelIndex v, std::uint8_t face_mask, bool set) {
  face_mask &= SemanticNode::kFaceMask;
  if (!indexInMap(v)) return MarkResult::kBadIndex;
  const octomap::OcTreeKey key = keyOf(v);
  SemanticNode* node = tree_.rootNode();
  if (node == nullptr) return MarkResult::kNotInfrastructure;
  unsigned depth = 0;
  for (; depth < kTreeDepth; ++depth) {
    if (!node->hasAnyChild()) break;
    SemanticNode* c = node->child(octomap::computeChildIdx(key, static_cast<int>(kTreeDepth - 1 - depth)));
    if (c == nullptr) return MarkResult::kNotInfrastructure;
    node = c;
  }
  if (classify(node) != Label::kInfraUninspected && classify(node) != Label::kInfraInspected) return MarkResult::kNotInfrastructure;
  const std::uint8_t bits = node->semantic() & face_mask;
  if (face_mask == 0 || (set ? bits == face_mask : bits == 0)) return MarkResult::kNoChange;
  // A voxel inside a pruned block: split the block down to the voxel first.
  if (!tree_.canAllocate(8 * (kTreeDepth - depth), kTreeDepth - depth)) return MarkResult::kOutOfMemory;
  for (; depth < kTreeDepth; ++depth) {
    if (!tree_.expandLeaf(node)) return MarkResult::kOutOfMemory;  // not reached: checked above
    node = node->child(octomap::computeChildIdx(key, static_cast<int>(kTreeDepth - 1 - depth)));
  }
  const Label before = classify(node);
  node->setSemantic(static_cast<std::uint8_t>(set ? node->semantic() | face_mask : node->semantic() & ~face_mask));
  const Label after = classify(node);
  if (before != after) {
    addCounts(before, 1, -1);
    addCounts(after, 1, +1);
  }
  noteTreeBytes();
  return MarkResult::kMarked;
}

}  // namespace gatsbi::map
