// Batched standard normals: the Philox4x32 words of a block of trials in SIMD lanes
// (pmu_philox), the ziggurat's fast path as a vectorised loop, and the rare normal that
// leaves it finished on its own redraw counters by the scalar code the reference uses.
#include "sepmon/monitor/pmu_sampler.hpp"

#include <Random123/philox.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

#include "sepmon/monitor/pmu_philox.hpp"
#include "sepmon/uncertainty/random_stream.hpp"

namespace sepmon::monitor::pmu {
namespace {

using Ziggurat = uncertainty::detail::NormalZiggurat<256>;
constexpr int kNormalsPerCall = 3;
constexpr int kPrimaryCalls = 256;  // sub < 256: primary calls; 256·(j + 1) + k: redraws

PhiloxKey keyOf(std::uint64_t seed) {
  return {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
}

std::uint32_t c1High(std::uint32_t sub) { return sub << 16; }

// The first attempt of normal p (0 … 2) of a call: u = 2·(m + ½)·2⁻³⁴ − 1 from the 34-bit
// m = word_p·4 + (2 bits of word 3), exact in double and symmetric about 0; the layer from 8
// further bits of word 3. Integer and double operations only (the 2^52 trick converts m), so
// the loop below vectorises without AVX-512DQ.
struct Attempt {
  double u;
  int layer;
};

// w < 2^52 as a double, exactly: its bits under 2^52's exponent, minus 2^52 (integer and
// double operations only, so loops of it vectorise without AVX-512DQ).
inline double exactFromBits(std::uint64_t w) {
  constexpr std::uint64_t kMagic = 0x4330000000000000ULL;  // the bits of 2^52
  const std::uint64_t bits = w | kMagic;
  double m;
  std::memcpy(&m, &bits, sizeof m);
  return m - 0x1.0p52;
}

inline double uniformPlusMinus34(std::uint64_t word_p, std::uint64_t extra) {
  return (exactFromBits((word_p << 2) | (extra >> 8)) + 0.5) * 0x1.0p-33 - 1.0;
}

inline std::uint64_t extraBits(std::uint64_t word3, int p) { return (word3 >> (10 * p)) & 0x3FF; }

inline Attempt firstAttempt(std::uint64_t word_p, std::uint64_t word3, int p) {
  const std::uint64_t extra = extraBits(word3, p);
  return {uniformPlusMinus34(word_p, extra), static_cast<int>(extra & Ziggurat::kLayerMask)};
}

// out[i] = the fast-path normal of lane i; reject[i] = 1 where the fast path rejects (then
// out[i] is not a draw: the caller finishes it).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void fastPathNormals(
    const std::uint64_t* __restrict word_p, const std::uint64_t* __restrict word3, int p, int count,
    const double* __restrict layer_x, const double* __restrict layer_ratio, double* __restrict out,
    unsigned char* __restrict reject) {
  for (int i = 0; i < count; ++i) {
    const std::uint64_t extra = extraBits(word3[i], p);
    const double u = uniformPlusMinus34(word_p[i], extra);
    const std::uint64_t layer = extra & Ziggurat::kLayerMask;
    // Unconditional loads (gathers), no control flow: the loop vectorises.
    out[i] = u * layer_x[layer];
    reject[i] = static_cast<unsigned char>(!(std::fabs(u) < layer_ratio[layer]));
  }
}

// The first of normal j's redraw calls, sub = 256·(j + 1).
std::uint32_t redrawCall(int j) { return static_cast<std::uint32_t>(kPrimaryCalls * (j + 1)); }

// Normal j's redraw counters as a Source of zigguratNormal: 64-bit words from consecutive
// pairs of 32-bit Philox words.
class RedrawSource {
 public:
  // blocks_used: how many of the normal's redraw calls were already consumed elsewhere (the
  // batched wedge tests use the first).
  RedrawSource(std::uint64_t seed, std::uint64_t stream, std::uint64_t n, int j,
               int blocks_used = 0)
      : key_{{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}},
        counter_{{static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(n >> 32),
                  static_cast<std::uint32_t>(stream), static_cast<std::uint32_t>(stream >> 32)}},
        sub_(redrawCall(j) + static_cast<std::uint32_t>(blocks_used)),
        end_(redrawCall(j) + kPrimaryCalls) {}

  std::uint64_t bits() noexcept {
    if (next_ == 4) refill();
    const std::uint64_t hi = block_.v[next_];
    const std::uint64_t lo = block_.v[next_ + 1];
    next_ += 2;
    return (hi << 32) | lo;
  }
  double uniform() noexcept { return uncertainty::detail::toOpenUnit(bits()); }

 private:
  void refill() noexcept {
    // 256 calls = 512 words: more would need ≥ 170 rejected attempts in a row (p < 1e-300).
    assert(sub_ < end_);
    r123::Philox4x32::ctr_type c = counter_;
    c.v[1] |= c1High(sub_++);
    block_ = r123::Philox4x32()(c, key_);
    next_ = 0;
  }

  r123::Philox4x32::key_type key_;
  r123::Philox4x32::ctr_type counter_;
  r123::Philox4x32::ctr_type block_{};
  std::uint32_t sub_;
  std::uint32_t end_;
  int next_ = 4;
};

double finishNormal(const Ziggurat& zig, Attempt first, std::uint64_t seed, std::uint64_t stream,
                    std::uint64_t n, int j) {
  RedrawSource source(seed, stream, n, j);
  return uncertainty::detail::zigguratNormal(zig, first.u, first.layer, source);
}

// The first attempts that leave the fast path in one drawSlotNormals call, finished together:
// the first redraw call of each (its counters differ in every word but the stream's) in SIMD
// lanes, and the wedge test that the first redraw's uniform decides in a vectorised loop.
// The ≈ half that the wedge rejects, and the base layer's tail, go on in the scalar code.
struct RejectBatch {
  static constexpr int kCapacity = 256;  // a multiple of kPhiloxLanePad
  int count = 0;
  std::int32_t lane[kCapacity];
  std::int32_t normal[kCapacity];
  std::int32_t layer[kCapacity];
  double u[kCapacity];
  std::uint32_t c0[kCapacity];
  std::uint32_t c1[kCapacity];
  std::uint64_t words[4 * kCapacity];
  double x[kCapacity];
  unsigned char accept[kCapacity];
};

// accept[k] = 1 where the wedge test of reject k passes with the uniform from words w0, w1 of
// its first redraw call (toOpenUnit of (w0 << 32) | w1, exactly as RedrawSource::uniform);
// x[k] is then its normal. The base layer (layer 0) never passes here.
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void wedgeTests(
    const double* __restrict u, const std::int32_t* __restrict layer,
    const std::uint64_t* __restrict w0, const std::uint64_t* __restrict w1, int count,
    const double* __restrict layer_x, const double* __restrict layer_f, double* __restrict x,
    unsigned char* __restrict accept) {
  for (int k = 0; k < count; ++k) {
    const std::int32_t l = layer[k];
    // (w0·2^32 + w1) >> 11 = w0·2^21 + (w1 >> 11): both parts exact, their sum (53 bits) too.
    const double m = exactFromBits(w0[k]) * 0x1.0p21 + exactFromBits(w1[k] >> 11);
    const double uniform = (m + 0.5) * 0x1.0p-53;
    const double xk = u[k] * layer_x[l];
    const double y = layer_f[l + 1] + uniform * (layer_f[l] - layer_f[l + 1]);
    x[k] = xk;
    accept[k] = static_cast<unsigned char>(
        (l != 0) & (y < uncertainty::detail::expNonPositive(-0.5 * xk * xk)));
  }
}

void finishRejects(RejectBatch& batch, const Ziggurat& zig, std::uint64_t seed,
                   std::uint64_t stream, std::uint64_t n0, double* out, int ld) {
  const int count = batch.count;
  if (count == 0) return;
  const auto n_of = [&](int k) {
    return n0 +
           static_cast<std::uint64_t>(kSlotsPerTrial) * static_cast<std::uint64_t>(batch.lane[k]);
  };
  const int padded = (count + kPhiloxLanePad - 1) / kPhiloxLanePad * kPhiloxLanePad;
  for (int k = 0; k < padded; ++k) {
    const std::uint64_t n = k < count ? n_of(k) : 0;
    batch.c0[k] = static_cast<std::uint32_t>(n);
    batch.c1[k] =
        static_cast<std::uint32_t>(n >> 32) | c1High(k < count ? redrawCall(batch.normal[k]) : 0);
  }
  constexpr int cap = RejectBatch::kCapacity;
  philox4x32Counters(keyOf(seed), batch.c0, batch.c1, static_cast<std::uint32_t>(stream),
                     static_cast<std::uint32_t>(stream >> 32), count, batch.words, cap);
  wedgeTests(batch.u, batch.layer, batch.words, batch.words + cap, count, zig.x, zig.f, batch.x,
             batch.accept);
  for (int k = 0; k < count; ++k) {
    const int j = batch.normal[k];
    double& o = out[static_cast<std::size_t>(j) * static_cast<std::size_t>(ld) +
                    static_cast<std::size_t>(batch.lane[k])];
    if (batch.accept[k]) {
      o = batch.x[k];
    } else if (batch.layer[k] == 0) {  // the tail, from the normal's own counters (rare)
      o = finishNormal(zig, {batch.u[k], 0}, seed, stream, n_of(k), j);
    } else {  // the wedge rejected: the next attempt from words 2, 3 of the same call
      const std::uint64_t word = (batch.words[2 * cap + k] << 32) | batch.words[3 * cap + k];
      RedrawSource source(seed, stream, n_of(k), j, 1);
      o = uncertainty::detail::zigguratNormal(
          zig, 2.0 * uncertainty::detail::toOpenUnit(word) - 1.0,
          static_cast<int>(word & Ziggurat::kLayerMask), source);
    }
  }
  batch.count = 0;
}

int paddedCount(int count) {
  return (count + kPhiloxLanePad - 1) / kPhiloxLanePad * kPhiloxLanePad;
}

}  // namespace

int slotWordsSize(int n, int count) {
  return 4 * ((n + kNormalsPerCall - 1) / kNormalsPerCall) * paddedCount(count);
}

double normalDrawBound() {
  constexpr double r = Ziggurat::kTailStart;
  // Smallest uniform: (0 + 0.5)·2⁻⁵³ = 2⁻⁵⁴; −ln 2⁻⁵⁴ = 54 ln 2. A relative 1e-12 absorbs rounding.
  return (r + 54.0 * std::log(2.0) / r) * (1.0 + 1e-12);
}

double slotNormal(std::uint64_t seed, std::uint64_t stream, std::uint64_t trial, int slot, int j) {
  assert(j >= 0 && j < kMaxSlotNormals && trial < kMaxTrials);
  const std::uint64_t n = slotCounter(trial, slot);
  const int call = j / kNormalsPerCall;
  const int p = j % kNormalsPerCall;
  const PhiloxKey key = keyOf(seed);
  const r123::Philox4x32::ctr_type c = {
      {static_cast<std::uint32_t>(n),
       static_cast<std::uint32_t>(n >> 32) | c1High(static_cast<std::uint32_t>(call)),
       static_cast<std::uint32_t>(stream), static_cast<std::uint32_t>(stream >> 32)}};
  const r123::Philox4x32::ctr_type w = r123::Philox4x32()(c, {{key.k0, key.k1}});
  return finishNormal(uncertainty::detail::normalZiggurat<256>(), firstAttempt(w.v[p], w.v[3], p),
                      seed, stream, n, j);
}

void drawSlotNormals(std::uint64_t seed, std::uint64_t stream, int slot, int n, std::uint64_t t0,
                     int count, double* out, int ld, std::uint64_t* words) {
  assert(n >= 0 && n <= kMaxSlotNormals && count >= 0 && ld >= count && slot >= 0 &&
         slot < kSlotsPerTrial && t0 + static_cast<std::uint64_t>(count) <= kMaxTrials);
  if (n == 0 || count == 0) return;
  const int calls = (n + kNormalsPerCall - 1) / kNormalsPerCall;
  const int padded = paddedCount(count);
  const auto pad = static_cast<std::size_t>(padded);
  const PhiloxKey key = keyOf(seed);
  const std::uint64_t n0 = slotCounter(t0, slot);
  const auto s_lo = static_cast<std::uint32_t>(stream);
  const auto s_hi = static_cast<std::uint32_t>(stream >> 32);
  // Word k of call c of trial i goes to words[(4c + k)·padded + i].
  for (int c = 0; c < calls; ++c)
    philox4x32Lanes(key, n0, kSlotsPerTrial, c1High(static_cast<std::uint32_t>(c)), s_lo, s_hi,
                    count, words + 4 * static_cast<std::size_t>(c) * pad, padded);
  const Ziggurat& zig = uncertainty::detail::normalZiggurat<256>();
  // ≈ 1.5 % of the first attempts leave the fast path (Σ ratio / 256 = 0.9851): found eight
  // lanes at a time in the reject bytes.
  constexpr int kChunk = 256;
  unsigned char reject[kChunk + 8] = {};
  RejectBatch batch;
  for (int j = 0; j < n; ++j) {
    const std::uint64_t* w = words + 4 * static_cast<std::size_t>(j / kNormalsPerCall) * pad;
    const int p = j % kNormalsPerCall;
    const std::uint64_t* wp = w + static_cast<std::size_t>(p) * pad;
    const std::uint64_t* w3 = w + 3 * pad;
    double* o = out + static_cast<std::size_t>(j) * ld;
    for (int start = 0; start < count; start += kChunk) {
      const int m = std::min(kChunk, count - start);
      fastPathNormals(wp + start, w3 + start, p, m, zig.x, zig.ratio, o + start, reject);
      std::fill(reject + m, reject + m + 8, 0);
      for (int i0 = 0; i0 < m; i0 += 8) {
        std::uint64_t bytes;
        std::memcpy(&bytes, reject + i0, sizeof bytes);
        for (; bytes != 0; bytes &= bytes - 1) {
          const int i = start + i0 + __builtin_ctzll(bytes) / 8;
          const Attempt first = firstAttempt(wp[i], w3[i], p);
          const int k = batch.count++;
          batch.lane[k] = i;
          batch.normal[k] = j;
          batch.layer[k] = first.layer;
          batch.u[k] = first.u;
          if (batch.count == RejectBatch::kCapacity)
            finishRejects(batch, zig, seed, stream, n0, out, ld);
        }
      }
    }
  }
  finishRejects(batch, zig, seed, stream, n0, out, ld);
}

}  // namespace sepmon::monitor::pmu
