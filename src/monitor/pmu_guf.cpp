// Law of propagation of the minimum distance in the standard-normal coordinates of the draws.
#include "sepmon/monitor/pmu_guf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sepmon/monitor/pmu_kernel.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"
#include "sepmon/uncertainty/law_of_propagation.hpp"

namespace sepmon::monitor::pmu {

int gufInputCount(const PmuFrame& frame) {
  return 3 * frame.global.keypoints_kept + (frame.joints_drawn ? frame.nq : 0);
}

double minimumDistanceAt(const PmuFrame& frame, const double* z) {
  std::array<Vec3, kJointSlot> p;  // keypoint term positions (≤ 255 terms)
  int next = 0;
  for (std::size_t t = 0; t < frame.keypoints.size(); ++t) {
    const KeypointTerm& kt = frame.keypoints[t];
    p[t] = kt.mean;
    if (frame.global.keypoint_kept[t]) {
      p[t] += kt.factor * Vec3(z[next], z[next + 1], z[next + 2]);
      next += 3;
    }
  }
  const Eigen::Map<const VecX> zq(z + next, frame.joints_drawn ? frame.nq : 0);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < frame.pairs.size(); ++i) {
    if (!frame.global.pair_kept[i]) continue;
    const PairTerm& pair = frame.pairs[i];
    const RobotTerm& rt = frame.robots[static_cast<std::size_t>(pair.robot)];
    const HumanTerm& ht = frame.humans[static_cast<std::size_t>(pair.human)];
    Vec3 ra = rt.a, rb = rt.b;
    if (frame.joints_drawn) {
      ra += rt.Ga * zq;
      rb += rt.Gb * zq;
    }
    const Vec3& pa = p[static_cast<std::size_t>(ht.a)];
    const Vec3& pb = p[static_cast<std::size_t>(ht.b)];
    Vec3 ha = pa, hb = pb;
    if (ht.extension > 0.0) {
      const Vec3 d = pb - pa;
      const double len = d.norm();
      ha = pb;
      hb = pb + (len > 0.0 ? ht.extension / len : 0.0) * d;
    }
    best = std::min(best, segmentDistance(ra, rb, ha, hb) - rt.radius - ht.radius);
  }
  return best;
}

PmuGuf lawOfPropagationOfMinimum(const PmuFrame& frame, double coverage, int ndig, double mcm_lo,
                                 double mcm_hi) {
  PmuGuf out;
  const int n = gufInputCount(frame);
  const VecX x = VecX::Zero(n);  // z at the estimates
  if (n == 0) {
    // Exact inputs: d has no uncertainty; the interval collapses onto the nominal distance.
    const double nominal = minimumDistanceAt(frame, x.data());
    out.lo = out.hi = nominal;
    const uncertainty::GufValidation v =
        uncertainty::validateGuf({nominal, nominal}, 0.0, {mcm_lo, mcm_hi}, ndig);
    out.validated = v.validated;
    out.d_low = v.d_low;
    out.d_high = v.d_high;
    return out;
  }
  const auto model = uncertainty::makeFunctionModel(
      static_cast<std::size_t>(n), 1,
      [&frame](const double* z, double* y) { y[0] = minimumDistanceAt(frame, z); });
  uncertainty::LpuOptions options;
  options.p = coverage;
  options.second_order = false;  // the GUM 5.1.2 note would cost n² model evaluations
  const MatX Ux = MatX::Identity(n, n);
  const VecX dof = VecX::Constant(n, std::numeric_limits<double>::infinity());
  const uncertainty::LpuResult lpu = uncertainty::lawOfPropagation(*model, x, Ux, dof, options);
  out.u = lpu.u[0];
  out.lo = lpu.intervals[0].low;
  out.hi = lpu.intervals[0].high;
  const uncertainty::GufValidation v =
      uncertainty::validateGuf(lpu.intervals[0], out.u, {mcm_lo, mcm_hi}, ndig);
  out.validated = v.validated;
  out.delta = v.delta;
  out.d_low = v.d_low;
  out.d_high = v.d_high;
  return out;
}

}  // namespace sepmon::monitor::pmu
