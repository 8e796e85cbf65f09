#pragma once
// Counter-based random numbers for reproducible parallel Monte Carlo. The draws of one trial are
// a pure function of (seed, stream, trial): Philox4x64-10 (Salmon et al., SC'11, via Random123)
// with key (seed, stream) and counter (trial, block, 0, 0). No state is shared between trials,
// so any split of the trials over threads gives bit-identical samples.
#include <Random123/philox.h>

#include <cmath>
#include <cstdint>

namespace sepmon::uncertainty {

namespace detail {
/// Ziggurat tables for the standard normal (Marsaglia & Tsang 2000, layer test as in Doornik 2005).
struct NormalZiggurat {
  static constexpr int kLayers = 128;
  static constexpr double kTailStart = 3.442619855899;       // r: start of the base layer's tail
  static constexpr double kLayerArea = 9.91256303526217e-3;  // v: area of every layer
  double x[kLayers + 1];  // layer right edges, x[0] = v / f(r) (base), x[1] = r, x[128] = 0
  double ratio[kLayers];  // x[i + 1] / x[i]: inside this fraction a draw is surely under f
};
const NormalZiggurat& normalZiggurat();

/// Uniform on (0, 1) from the top 53 bits of a word, centred in its cell (never 0 or 1).
inline double toOpenUnit(std::uint64_t word) noexcept {
  return (static_cast<double>(word >> 11) + 0.5) * 0x1.0p-53;
}

/// The ziggurat from a first attempt: `u` uniform on (−1, 1) and `layer` uniform on 0 … 127,
/// independent. Rejected attempts continue with 64-bit words of `source` (u from the top 53
/// bits, the layer from the low 7) and its uniforms; the base layer's tail (beyond r) by
/// Marsaglia's exponential proposal. Source: bits() → 64 random bits, uniform() → (0, 1).
template <class Source>
double zigguratNormal(const NormalZiggurat& z, double u, int layer, Source& source) noexcept {
  for (;;) {
    if (std::fabs(u) < z.ratio[layer]) return u * z.x[layer];
    if (layer == 0) {
      constexpr double r = NormalZiggurat::kTailStart;
      double x;
      double y;
      do {
        x = -std::log(source.uniform()) / r;
        y = -std::log(source.uniform());
      } while (2.0 * y < x * x);
      return u < 0.0 ? -(r + x) : r + x;
    }
    const double x = u * z.x[layer];
    const double f_outer = std::exp(-0.5 * (z.x[layer] * z.x[layer] - x * x));
    const double f_inner = std::exp(-0.5 * (z.x[layer + 1] * z.x[layer + 1] - x * x));
    if (f_inner + source.uniform() * (f_outer - f_inner) < 1.0) return x;
    const std::uint64_t word = source.bits();
    u = 2.0 * toOpenUnit(word) - 1.0;       // top 53 bits
    layer = static_cast<int>(word & 0x7F);  // low 7 bits: independent of u
  }
}
}  // namespace detail

/// Random draws of one Monte Carlo trial: construct it from (seed, stream, trial) and draw.
/// Same arguments → same sequence of uniforms and normals, on any thread. Cheap to construct
/// (a few words on the stack); allocates nothing.
///
/// Usage (one trial of the monitor's distance model):
///   RandomStream rng(seed, frame_index, trial);
///   for (auto& p : keypoints) p += sigma * Vec3(rng.normal(), rng.normal(), rng.normal());
class RandomStream {
 public:
  RandomStream(std::uint64_t seed, std::uint64_t stream, std::uint64_t trial) noexcept
      : key_{{seed, stream}}, counter_{{trial, 0, 0, 0}}, zig_(&detail::normalZiggurat()) {}

  /// 64 random bits.
  std::uint64_t bits() noexcept {
    if (next_ == 4) refill();
    return block_.v[next_++];
  }

  /// Uniform on the open interval (0, 1): 53 random bits, centred in their cell (never 0 or 1).
  double uniform() noexcept { return toOpenUnit(bits()); }

  /// Standard normal N(0, 1), exact ziggurat method (≈ 99 % of draws take one 64-bit word).
  double normal() noexcept {
    const std::uint64_t word = bits();
    return detail::zigguratNormal(*zig_, 2.0 * detail::toOpenUnit(word) - 1.0,
                                  static_cast<int>(word & 0x7F), *this);
  }

  std::uint64_t trial() const noexcept { return counter_.v[0]; }

 private:
  static double toOpenUnit(std::uint64_t word) noexcept { return detail::toOpenUnit(word); }

  void refill() noexcept {
    block_ = r123::Philox4x64()(counter_, key_);
    ++counter_.v[1];
    next_ = 0;
  }

  r123::Philox4x64::key_type key_;
  r123::Philox4x64::ctr_type counter_;
  r123::Philox4x64::ctr_type block_{};
  int next_ = 4;
  const detail::NormalZiggurat* zig_;
};

}  // namespace sepmon::uncertainty
