#include "sepmon/perception/ray_length_constraint.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sepmon::perception {
namespace {

constexpr int kNewtonSteps = 8;

// Residual r = |p(t) − a| − L of one anchor and its derivative along the ray.
struct Residual {
  double r = 0.0;
  double dr_dt = 0.0;
};

Residual residual(const Vec3& origin, const Vec3& dir, double t, const RayAnchor& a) {
  const Vec3 v = origin + t * dir - a.p_world;
  const double n = v.norm();
  Residual out;
  out.r = n - a.length_m;
  out.dr_dt = n > 0.0 ? dir.dot(v) / n : 0.0;
  return out;
}

bool withinGates(const Vec3& origin, const Vec3& dir, double t,
                 const std::vector<RayAnchor>& anchors, double k) {
  for (const RayAnchor& a : anchors)
    if (std::abs(residual(origin, dir, t, a).r) > k * a.sigma_m) return false;
  return true;
}

// Gauss–Newton on the weighted residuals from t0, kept at t >= t_min; with `measured`, its
// depth is one more residual (t − t_m)/σ_m.
double refine(const Vec3& origin, const Vec3& dir, double t0, double t_min,
              const std::vector<RayAnchor>& anchors, const RayDepth* measured = nullptr) {
  double t = std::max(t0, t_min);
  for (int step = 0; step < kNewtonSteps; ++step) {
    double jtj = 0.0, jtr = 0.0;
    if (measured != nullptr) {
      const double w = 1.0 / (measured->sigma * measured->sigma);
      jtj += w;
      jtr += w * (t - measured->t);
    }
    for (const RayAnchor& a : anchors) {
      const Residual e = residual(origin, dir, t, a);
      const double w = 1.0 / (a.sigma_m * a.sigma_m);
      jtj += w * e.dr_dt * e.dr_dt;
      jtr += w * e.dr_dt * e.r;
    }
    if (!(jtj > 0.0)) break;
    t = std::max(t_min, t - jtr / jtj);
  }
  return t;
}

double sigmaAt(const Vec3& origin, const Vec3& dir, double t, const std::vector<RayAnchor>& anchors,
               const RayDepth* measured = nullptr) {
  double info = measured != nullptr ? 1.0 / (measured->sigma * measured->sigma) : 0.0;
  for (const RayAnchor& a : anchors) {
    const double g = residual(origin, dir, t, a).dr_dt;
    info += g * g / (a.sigma_m * a.sigma_m);
  }
  return info > 0.0 ? 1.0 / std::sqrt(info) : std::numeric_limits<double>::infinity();
}

}  // namespace

const char* toString(RayConstraintResult result) {
  switch (result) {
    case RayConstraintResult::kNoAnchor:
      return "no anchor";
    case RayConstraintResult::kConsistent:
      return "consistent";
    case RayConstraintResult::kMoved:
      return "moved";
    case RayConstraintResult::kRejected:
      return "rejected";
  }
  return "?";
}

RayConstraintResult constrainOnRay(const Vec3& origin, const Vec3& dir, RayDepth measured,
                                   double t_min, const std::vector<RayAnchor>& anchors,
                                   const RayConstraintConfig& config, RayDepth* out) {
  if (anchors.empty()) return RayConstraintResult::kNoAnchor;
  bool consistent = true;
  for (const RayAnchor& a : anchors) {
    const Residual e = residual(origin, dir, measured.t, a);
    const double s2 = a.sigma_m * a.sigma_m + std::pow(e.dr_dt * measured.sigma, 2);
    consistent &= e.r * e.r <= config.gate_k * config.gate_k * s2;
  }
  if (consistent && measured.sigma > 0.0) {
    // Both tell where the joint is: the measured depth and the bones, weighted.
    out->t = refine(origin, dir, measured.t, 0.0, anchors, &measured);
    out->sigma = sigmaAt(origin, dir, out->t, anchors, &measured);
    return RayConstraintResult::kConsistent;
  }
  // Start points: where the ray meets each anchor's sphere, or passes nearest to its centre,
  // and the nearest admissible point.
  std::vector<double> starts{t_min};
  for (const RayAnchor& a : anchors) {
    const Vec3 w = a.p_world - origin;
    const double b = dir.dot(w);
    const double disc = b * b - w.squaredNorm() + a.length_m * a.length_m;
    if (disc < 0.0) {
      starts.push_back(b);
    } else {
      starts.push_back(b - std::sqrt(disc));
      starts.push_back(b + std::sqrt(disc));
    }
  }
  // Distinct local solutions that fit every gate.
  std::vector<double> fits;
  for (double s : starts) {
    const double t = refine(origin, dir, s, t_min, anchors);
    if (!(t > 0.0) || !withinGates(origin, dir, t, anchors, config.gate_k)) continue;
    bool known = false;
    for (double f : fits) known |= std::abs(f - t) < 1e-6;
    if (!known) fits.push_back(t);
  }
  if (fits.empty()) return RayConstraintResult::kRejected;
  const auto [lo, hi] = std::minmax_element(fits.begin(), fits.end());
  double t = *lo, sigma = 0.0;
  if (*hi - *lo > 0.0) {
    // Two or more places fit: their midpoint, the spread covering them.
    const double s =
        std::max(sigmaAt(origin, dir, *lo, anchors), sigmaAt(origin, dir, *hi, anchors));
    t = 0.5 * (*lo + *hi);
    sigma = std::hypot(0.5 * (*hi - *lo), s);
  } else {
    sigma = sigmaAt(origin, dir, t, anchors);
  }
  if (!(sigma <= config.max_sigma_m)) return RayConstraintResult::kRejected;
  out->t = t;
  out->sigma = sigma;
  return RayConstraintResult::kMoved;
}

}  // namespace sepmon::perception
