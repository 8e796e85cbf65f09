#include "sepmon/perception/keypoint_lifting.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "sepmon/perception/pixel_projection.hpp"

namespace sepmon::perception {
namespace {

// A surface in front of the keypoint's own capsules by more than this is another body part.
constexpr double kOcclusionMargin_m = 0.02;
// A keypoint the reference lacks: its depth is expected within this per skeleton hop of the
// nearest keypoint the reference has, and its surface→centre offset is uncertain by at
// least kUnreferencedOffsetSigma_m (a body part's half thickness).
constexpr double kHopDepth_m = 0.25;
constexpr double kUnreferencedOffsetSigma_m = 0.05;
// Asymptotic efficiency of the median of n Gaussian samples: sigma·sqrt(pi/2)/sqrt(n).
constexpr double kMedianEfficiency = 1.2533141373155;
// Standard deviation of 1.4826·MAD over n normal samples, in units of sigma/sqrt(n)
// (asymptotic: 1/sqrt(2·0.3675)), and the one-sided 95 % normal quantile that tests a
// window's spread against the sensor noise.
constexpr double kMadSdFactor = 1.1664;
constexpr double kSpreadTestQuantile = 1.6448536269514722;

// Interval of the ray inside a ball.
bool intersectRaySphere(const Vec3& o, const Vec3& u, const Vec3& c, double r, double* t0,
                        double* t1) {
  const Vec3 m = o - c;
  const double b = m.dot(u);
  const double disc = b * b - (m.squaredNorm() - r * r);
  if (disc < 0.0) return false;
  const double s = std::sqrt(disc);
  *t0 = -b - s;
  *t1 = -b + s;
  return true;
}

double depthAt(const cv::Mat& depth, int row, int col, double depth_scale) {
  if (depth.type() == CV_16UC1) return depth.at<std::uint16_t>(row, col) * depth_scale;
  const float v = depth.at<float>(row, col);
  return std::isfinite(v) ? static_cast<double>(v) : 0.0;
}

// Median and 1.4826·MAD of the sorted samples [lo, hi).
double medianOfSorted(std::vector<double>::const_iterator lo, int size) {
  const auto mid = lo + size / 2;
  return size % 2 == 1 ? *mid : 0.5 * (*(mid - 1) + *mid);
}

double robustSpread(std::vector<double>::const_iterator lo, int size, double median) {
  double dev[64];
  const int n = std::min(size, 64);
  for (int i = 0; i < n; ++i) dev[i] = std::abs(*(lo + i) - median);
  std::sort(dev, dev + n);
  const double mad = n % 2 == 1 ? dev[n / 2] : 0.5 * (dev[n / 2 - 1] + dev[n / 2]);
  return 1.482602218505602 * mad;
}

}  // namespace

double KeypointNoiseModel::sigma(double confidence) const {
  return sigma_px / std::sqrt(std::max(confidence, confidence_floor));
}

bool intersectRayCapsule(const Vec3& origin, const Vec3& dir, const geometry::Capsule& capsule,
                         double* t_near, double* t_far) {
  assert(std::abs(dir.norm() - 1.0) < 1e-6);
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  auto merge = [&](double a, double b) {
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  };
  const double r = capsule.radius;
  double t0, t1;
  if (intersectRaySphere(origin, dir, capsule.a, r, &t0, &t1)) merge(t0, t1);
  if (intersectRaySphere(origin, dir, capsule.b, r, &t0, &t1)) merge(t0, t1);
  const Vec3 d = capsule.b - capsule.a;
  const double length = d.norm();
  if (length > 1e-12) {
    // Cylinder side: the part of the ray within r of the axis line and between the end caps.
    const Vec3 axis = d / length;
    const Vec3 m = origin - capsule.a;
    const double u_ax = dir.dot(axis), m_ax = m.dot(axis);
    const Vec3 u_perp = dir - u_ax * axis, m_perp = m - m_ax * axis;
    const double A = u_perp.squaredNorm(), B = 2.0 * m_perp.dot(u_perp);
    const double C = m_perp.squaredNorm() - r * r;
    double c0 = -std::numeric_limits<double>::infinity(), c1 = -c0;
    bool inside_radius = true;
    if (A > 1e-14) {
      const double disc = B * B - 4.0 * A * C;
      if (disc < 0.0) {
        inside_radius = false;
      } else {
        const double s = std::sqrt(disc);
        c0 = (-B - s) / (2.0 * A);
        c1 = (-B + s) / (2.0 * A);
      }
    } else {
      inside_radius = C <= 0.0;  // ray parallel to the axis
    }
    if (inside_radius) {
      if (std::abs(u_ax) > 1e-14) {
        double s0 = -m_ax / u_ax, s1 = (length - m_ax) / u_ax;
        if (s0 > s1) std::swap(s0, s1);
        c0 = std::max(c0, s0);
        c1 = std::min(c1, s1);
      } else if (m_ax < 0.0 || m_ax > length) {
        c1 = c0 - 1.0;  // parallel to the caps and outside the slab
      }
      if (c0 <= c1 && std::isfinite(c0) && std::isfinite(c1)) merge(c0, c1);
    }
  }
  if (!(lo <= hi)) return false;
  *t_near = lo;
  *t_far = hi;
  return true;
}

bool robustSurfaceDepth(const cv::Mat& depth, double depth_scale, const DepthNoiseModel& noise,
                        double fx, const Vec2& pixel_px, const LiftingConfig& config,
                        double expected_depth_m, std::vector<double>& scratch, SurfaceDepth* out,
                        double extra_band_m) {
  *out = SurfaceDepth{};
  if (depth.empty()) return false;
  if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1) {
    throw std::invalid_argument("robustSurfaceDepth: depth image must be CV_16UC1 or CV_32FC1");
  }
  const int col0 = static_cast<int>(std::lround(pixel_px.x()));
  const int row0 = static_cast<int>(std::lround(pixel_px.y()));
  const int w = config.window_radius_px;
  const int r0 = std::max(0, row0 - w), r1 = std::min(depth.rows - 1, row0 + w);
  const int c0 = std::max(0, col0 - w), c1 = std::min(depth.cols - 1, col0 + w);
  scratch.clear();
  for (int row = r0; row <= r1; ++row) {
    for (int col = c0; col <= c1; ++col) {
      const double z = depthAt(depth, row, col, depth_scale);
      if (z >= noise.min_range && z <= noise.max_range) scratch.push_back(z);
    }
  }
  const int n = static_cast<int>(scratch.size());
  if (n < config.min_samples) return false;
  std::sort(scratch.begin(), scratch.end());
  const int needed =
      std::max(config.min_samples, static_cast<int>(std::ceil(config.min_cluster_fraction * n)));
  int begin = -1, size = 0;
  if (expected_depth_m > 0.0) {
    // Samples of the expected surface: within the band around the expected depth. Another
    // surface nearer than the band (a limb in front) does not pull the median.
    const double band =
        std::max(config.cluster_gap_m, 3.0 * noise.sigmaZ(expected_depth_m, fx)) + extra_band_m;
    const auto lo = std::lower_bound(scratch.begin(), scratch.end(), expected_depth_m - band);
    const auto hi = std::upper_bound(scratch.begin(), scratch.end(), expected_depth_m + band);
    if (hi - lo >= needed) {
      begin = static_cast<int>(lo - scratch.begin());
      size = static_cast<int>(hi - lo);
    }
  } else {
    int first = 0;
    for (int i = 1; i <= n && begin < 0; ++i) {
      const bool split =
          i == n || scratch[i] - scratch[i - 1] >
                        std::max(config.cluster_gap_m, 3.0 * noise.sigmaZ(scratch[i - 1], fx));
      if (!split) continue;
      if (i - first >= needed) {  // the nearest surface
        begin = first;
        size = i - first;
      }
      first = i;  // too few samples: flying pixels or noise in front of the surface
    }
  }
  if (begin < 0) return false;
  const auto first = scratch.cbegin() + begin;
  out->samples = size;
  out->depth_m = medianOfSorted(first, size);
  out->spread_m = robustSpread(first, size, out->depth_m);
  // Plane z = a + b·du + c·dv through the samples used (second pass over the window).
  const double z_lo = *first, z_hi = *(first + (size - 1));
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Atz = Eigen::Vector3d::Zero();
  for (int row = r0; row <= r1; ++row) {
    for (int col = c0; col <= c1; ++col) {
      const double z = depthAt(depth, row, col, depth_scale);
      if (z < z_lo || z > z_hi || z < noise.min_range || z > noise.max_range) continue;
      const Eigen::Vector3d a(1.0, col - col0, row - row0);
      AtA += a * a.transpose();
      Atz += a * z;
    }
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(AtA);
  if (AtA(1, 1) > 0.0 && AtA(2, 2) > 0.0 && ldlt.info() == Eigen::Success) {
    const Eigen::Vector3d plane = ldlt.solve(Atz);
    double g2 = plane.tail<2>().squaredNorm();
    if (!config.correlated_depth_noise) {
      // Independent pixel noise alone makes the fitted slope scatter: E|ĝ|² = |g|² + tr Cov(ĝ).
      const double var = std::pow(noise.sigmaZ(out->depth_m, fx), 2);
      const Eigen::Matrix3d inv = ldlt.solve(Eigen::Matrix3d::Identity());
      g2 = std::max(0.0, g2 - var * (inv(1, 1) + inv(2, 2)));
    }
    if (std::isfinite(g2)) out->slope_m_per_px = std::sqrt(g2);
  }
  return true;
}

double surfaceDepthVariance(const SurfaceDepth& surface, double sigma_pixel_m,
                            bool correlated_noise) {
  assert(surface.samples > 0);
  const double noise2 = sigma_pixel_m * sigma_pixel_m;
  const double spread2 = surface.spread_m * surface.spread_m;
  if (correlated_noise) {
    // The window's pixels err together: its median is as noisy as one pixel, and a spread
    // beyond the sensor noise is structure or a second surface, which biases the median.
    return noise2 + std::max(0.0, spread2 - noise2);
  }
  // Independent pixel noise: the spread is itself an estimate, 1.4826·MAD of n samples, whose
  // square scatters by 2·1.1664/sqrt(n) of the noise variance (the MAD's asymptotic
  // efficiency for a normal sample is 0.3675). A spread within the one-sided 95 % bound of that
  // is the pixels' own scatter (the sensor noise, and the depth rays' lateral jitter on a
  // tilted surface): it averages over the window like the noise, with the median's
  // efficiency. Beyond the bound it is structure (a rim, a second surface in the band),
  // which biases the median and counts in full.
  const double n = static_cast<double>(surface.samples);
  const double bound2 = noise2 * (1.0 + kSpreadTestQuantile * 2.0 * kMadSdFactor / std::sqrt(n));
  if (spread2 > bound2)
    return kMedianEfficiency * kMedianEfficiency * noise2 / n + spread2 - noise2;
  return kMedianEfficiency * kMedianEfficiency * std::max(noise2, spread2) / n;
}

KeypointLifter::KeypointLifter(const geometry::Skeleton& skeleton, LiftingConfig config)
    : skeleton_(skeleton), config_(config) {
  if (config_.window_radius_px < 0 || config_.window_radius_px > 3 || config_.min_samples < 1 ||
      config_.offset_residual_fraction < 0.0 || config_.offset_passes < 1) {
    throw std::invalid_argument("KeypointLifter: invalid LiftingConfig");
  }
  radius_.assign(static_cast<std::size_t>(skeleton_.numKeypoints()), 0.0);
  neighbours_.assign(static_cast<std::size_t>(skeleton_.numKeypoints()), {});
  for (const geometry::Segment& s : skeleton_.segments()) {
    neighbours_[static_cast<std::size_t>(s.a)].push_back(s.b);
    neighbours_[static_cast<std::size_t>(s.b)].push_back(s.a);
  }
  for (const geometry::Segment& s : skeleton_.segments()) {
    for (int k : {s.a, s.b}) {
      if (!touches(s, k)) continue;
      auto& r = radius_[static_cast<std::size_t>(k)];
      r = std::max(r, s.radius);
    }
  }
}

bool KeypointLifter::touches(const geometry::Segment& s, int k) {
  return s.b == k || (s.isBone() && s.a == k);
}

int KeypointLifter::nearestReferenced(int k, const std::vector<bool>& valid, int* hops) const {
  // Breadth-first over the segments, at most two hops.
  std::vector<int>& seen = bfs_;
  seen.assign(radius_.size(), -1);
  std::vector<int>& queue = bfs_queue_;
  queue.assign(1, k);
  seen[static_cast<std::size_t>(k)] = 0;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int u = queue[head];
    const int d = seen[static_cast<std::size_t>(u)];
    if (u != k && valid[static_cast<std::size_t>(u)]) {
      *hops = d;
      return u;
    }
    if (d >= 2) continue;
    for (int v : neighbours_[static_cast<std::size_t>(u)]) {
      if (seen[static_cast<std::size_t>(v)] >= 0) continue;
      seen[static_cast<std::size_t>(v)] = d + 1;
      queue.push_back(v);
    }
  }
  return -1;
}

double KeypointLifter::surfaceOffset(int k, const Vec3& origin, const std::vector<Vec3>& p,
                                     const std::vector<bool>& ok, const std::vector<Mat3>* cov,
                                     bool* occluded, double* sigma_m) const {
  *occluded = false;
  *sigma_m = 0.0;
  const auto kk = static_cast<std::size_t>(k);
  if (!ok[kk]) return radius_[kk];
  const Vec3 dir = (p[kk] - origin).normalized();
  const double t_centre = (p[kk] - origin).norm();
  // The end cap of the keypoint's largest segment is a ball of radius_[k] around it, whether
  // or not that segment's other end is known: without it, a shoulder whose hip is missing
  // would take the collarbone's radius (0.08 m) for the flank's (0.15 m).
  double own = t_centre - radius_[kk];  // keypoints on no segment are surface points
  double first = own;
  int first_capsule = -1;  // -1: the keypoint's own end cap
  const auto& segments = skeleton_.segments();
  for (std::size_t i = 0; i < capsules_.capsules.size(); ++i) {
    const geometry::Capsule& c = capsules_.capsules[i];
    if (c.radius <= 0.0) continue;
    double t0, t1;
    if (!intersectRayCapsule(origin, dir, c, &t0, &t1)) continue;
    if (t0 > t_centre || t1 < 0.0) continue;  // wholly behind the centre or the camera
    if (touches(segments[static_cast<std::size_t>(capsules_.segment[i])], k))
      own = std::min(own, t0);
    if (t0 < first - 1e-9) {
      first = t0;
      first_capsule = static_cast<int>(i);
    }
  }
  *occluded = first < own - kOcclusionMargin_m;
  if (first_capsule >= 0 && cov != nullptr) {
    // A capsule's side sets the offset, not the end cap that moves with the centre: the
    // offset depends on where that capsule's ends are. Its variance from the reference's
    // covariances of those ends and of the centre, by symmetric sigma points along each
    // covariance's principal axes (the capsule rebuilt from the moved ends; the other surfaces
    // held).
    const auto ci = static_cast<std::size_t>(first_capsule);
    const geometry::Segment& s = segments[static_cast<std::size_t>(capsules_.segment[ci])];
    double others = std::numeric_limits<double>::infinity();  // the other capsules' first
    for (std::size_t i = 0; i < capsules_.capsules.size(); ++i) {
      const geometry::Capsule& c = capsules_.capsules[i];
      double t0, t1;
      if (i == ci || c.radius <= 0.0 || !intersectRayCapsule(origin, dir, c, &t0, &t1)) continue;
      if (t0 <= t_centre && t1 >= 0.0) others = std::min(others, t0);
    }
    auto offsetWith = [&](const Vec3& pa, const Vec3& pb, const Vec3& pk) {
      geometry::Capsule c{pa, pb, s.radius};
      if (!s.isBone()) {
        const Vec3 d = pb - pa;
        c.a = pb;
        c.b = pb + (s.extension / std::max(d.norm(), 1e-9)) * d;
      }
      const double tc = (pk - origin).dot(dir);
      double f = std::min(others, tc - radius_[kk]);
      double t0, t1;
      if (intersectRayCapsule(origin, dir, c, &t0, &t1) && t1 >= 0.0) f = std::min(f, t0);
      return tc - std::max(0.0, f);
    };
    const int ends[3] = {s.a, s.b, k};
    double var = 0.0;
    for (int e = 0; e < 3; ++e) {
      if (e == 2 && (k == s.a || k == s.b)) break;  // the centre is one of the ends
      const auto ke = static_cast<std::size_t>(ends[e]);
      const Eigen::SelfAdjointEigenSolver<Mat3> eig((*cov)[ke]);
      for (int j = 0; j < 3; ++j) {
        const Vec3 step =
            std::sqrt(std::max(0.0, eig.eigenvalues()(j))) * eig.eigenvectors().col(j);
        if (!(step.squaredNorm() > 0.0)) continue;
        const Vec3& pa = p[static_cast<std::size_t>(s.a)];
        const Vec3& pb = p[static_cast<std::size_t>(s.b)];
        const Vec3& pk = p[kk];
        auto moved = [&](double sign) {
          Vec3 a2 = pa, b2 = pb, k2 = pk;
          if (ends[e] == s.a) a2 += sign * step;
          if (ends[e] == s.b) b2 += sign * step;
          if (ends[e] == k) k2 += sign * step;
          return offsetWith(a2, b2, k2);
        };
        const double d = 0.5 * (moved(1.0) - moved(-1.0));
        var += d * d;
      }
    }
    *sigma_m = std::sqrt(var);
  }
  return std::max(0.0, t_centre - std::max(0.0, first));
}

void KeypointLifter::compose(const Camera& camera, const Vec2& xn, const SurfaceDepth& surface,
                             double offset, LiftedKeypoint& out, double offset_sigma_min,
                             double offset_sigma_geometry) const {
  const Intrinsics& K = camera.intrinsics;
  const Vec3 n(xn.x(), xn.y(), 1.0);
  const double n_norm = n.norm();
  const double z_surface = surface.depth_m;
  const double z_centre = z_surface + offset / n_norm;
  const double sigma_pixel = camera.noise.sigmaZ(z_surface, K.fx);
  const double var_px = out.sigma_px * out.sigma_px + camera.noise.sigma_px * camera.noise.sigma_px;
  // The slope turns the keypoint's pixel error into a depth error of the sampled surface.
  const double sigma_z =
      std::sqrt(surfaceDepthVariance(surface, sigma_pixel, config_.correlated_depth_noise) +
                surface.slope_m_per_px * surface.slope_m_per_px * var_px);
  // The body's shape against the model's capsules (offset_residual_fraction), and the
  // reference's own uncertainty where another part's surface sets the offset.
  const double sigma_offset_z =
      std::max(std::hypot(config_.offset_residual_fraction * offset, offset_sigma_geometry),
               offset_sigma_min) /
      n_norm;
  const double var_zc = sigma_z * sigma_z + sigma_offset_z * sigma_offset_z;
  const Mat2 J_inv = pixelJacobian(K, xn).inverse();
  Mat3 cov_cam = Mat3::Zero();
  cov_cam.topLeftCorner<2, 2>() = z_centre * z_centre * var_px * J_inv * J_inv.transpose();
  cov_cam += var_zc * n * n.transpose();
  const Mat3 R = camera.T_world_camera.linear();
  out.p_world = camera.T_world_camera * (z_centre * n);
  out.cov_world = R * cov_cam * R.transpose();
  out.surface_depth_m = z_surface;
  out.centre_depth_m = z_centre;
  out.sigma_depth_m = std::sqrt(var_zc);
  out.offset_m = offset;
  out.valid = true;
}

void KeypointLifter::lift(const Camera& camera, const cv::Mat& depth, const OpenPosePerson& person,
                          const HumanObservation* reference, std::vector<LiftedKeypoint>& out) {
  const int num = skeleton_.numKeypoints();
  const auto n = static_cast<std::size_t>(num);
  if (static_cast<int>(person.pixel.size()) != num) {
    throw std::invalid_argument("KeypointLifter::lift: person has " +
                                std::to_string(person.pixel.size()) + " 2D keypoints, skeleton " +
                                std::to_string(num));
  }
  if (reference != nullptr && reference->numKeypoints() != num) {
    throw std::invalid_argument("KeypointLifter::lift: reference keypoint count mismatch");
  }
  out.assign(n, LiftedKeypoint{});
  xn_.resize(n);
  surface_.assign(n, SurfaceDepth{});
  const Vec3 origin = camera.T_world_camera.translation();
  const KeypointNoiseModel& noise2d = config_.keypoint_noise;
  for (std::size_t k = 0; k < n; ++k) {
    LiftedKeypoint& o = out[k];
    if (!person.valid2d[k] || person.confidence[k] < noise2d.min_confidence) continue;
    o.has_2d = true;
    o.pixel_px = person.pixel[k];
    o.confidence = person.confidence[k];
    o.sigma_px = noise2d.sigma(o.confidence);
    xn_[k] = pixelToNormalized(camera.intrinsics, o.pixel_px);
  }
  if (reference != nullptr) {
    // The reference's capsules give each offset and the surface depth to expect.
    geometry::buildHumanCapsules(skeleton_, reference->p_world, reference->valid, capsules_);
    for (std::size_t k = 0; k < n; ++k) {
      LiftedKeypoint& o = out[k];
      if (!o.has_2d || !camera.has_depth) continue;
      double offset_sigma = 0.0;
      const double offset =
          surfaceOffset(static_cast<int>(k), origin, reference->p_world, reference->valid,
                        &reference->cov, &o.occluded, &offset_sigma);
      double expected = 0.0, extra_band = 0.0, offset_sigma_min = 0.0;
      if (reference->valid[k]) {
        const Vec3 n_cam(xn_[k].x(), xn_[k].y(), 1.0);
        const double t_centre = (reference->p_world[k] - origin).norm();
        expected = std::max(0.0, (t_centre - offset) / n_cam.norm());
      } else {
        // Not in the reference: expect the depth of the nearest keypoint that is, give the
        // band a body part's depth per skeleton hop, and count the offset as a guess.
        int hops = 0;
        const int near = nearestReferenced(static_cast<int>(k), reference->valid, &hops);
        if (near >= 0) {
          const Vec3 p_cam =
              camera.T_world_camera.inverse() * reference->p_world[static_cast<std::size_t>(near)];
          expected = p_cam.z();
          extra_band = kHopDepth_m * hops;
        }
        offset_sigma_min = kUnreferencedOffsetSigma_m;
      }
      if (robustSurfaceDepth(depth, camera.depth_scale, camera.noise, camera.intrinsics.fx,
                             o.pixel_px, config_, expected, scratch_, &surface_[k], extra_band)) {
        compose(camera, xn_[k], surface_[k], offset, o, offset_sigma_min, offset_sigma);
      }
    }
    // The keypoints the reference lacks took their own radius as the offset, uncertain by a
    // body part's half thickness. Their offsets again, from the reference completed with this
    // camera's lifts of them: the surface geometry from the best estimate of each part.
    centres_ = reference->p_world;
    centre_ok_ = reference->valid;
    centre_cov_ = reference->cov;
    bool completed = false;
    for (std::size_t k = 0; k < n; ++k) {
      if (reference->valid[k] || !out[k].valid) continue;
      centres_[k] = out[k].p_world;
      centre_ok_[k] = true;
      centre_cov_[k] = out[k].cov_world;
      completed = true;
    }
    if (!completed) return;
    geometry::buildHumanCapsules(skeleton_, centres_, centre_ok_, capsules_);
    for (std::size_t k = 0; k < n; ++k) {
      LiftedKeypoint& o = out[k];
      if (reference->valid[k] || !o.valid) continue;
      double offset_sigma = 0.0;
      const double offset = surfaceOffset(static_cast<int>(k), origin, centres_, centre_ok_,
                                          &centre_cov_, &o.occluded, &offset_sigma);
      compose(camera, xn_[k], surface_[k], offset, o, 0.0, offset_sigma);
    }
    return;
  }
  for (std::size_t k = 0; k < n; ++k) {
    LiftedKeypoint& o = out[k];
    if (!o.has_2d || !camera.has_depth) continue;
    robustSurfaceDepth(depth, camera.depth_scale, camera.noise, camera.intrinsics.fx, o.pixel_px,
                       config_, 0.0, scratch_, &surface_[k]);
  }
  // Offsets from the capsules of the estimate (p, ok); nullptr: each keypoint's radius.
  auto composeAll = [&](const std::vector<Vec3>* p, const std::vector<bool>* ok) {
    if (p != nullptr) geometry::buildHumanCapsules(skeleton_, *p, *ok, capsules_);
    for (std::size_t k = 0; k < n; ++k) {
      if (surface_[k].samples == 0) continue;
      LiftedKeypoint& o = out[k];
      double offset = radius_[k];
      if (p != nullptr) {
        double unused_sigma = 0.0;
        offset = surfaceOffset(static_cast<int>(k), origin, *p, *ok, nullptr, &o.occluded,
                               &unused_sigma);
      }
      compose(camera, xn_[k], surface_[k], offset, o);
    }
  };
  composeAll(nullptr, nullptr);
  for (int pass = 1; pass < config_.offset_passes + 1; ++pass) {
    centres_.resize(n);
    centre_ok_.assign(n, false);
    for (std::size_t k = 0; k < n; ++k) {
      centres_[k] = out[k].p_world;
      centre_ok_[k] = out[k].valid;
    }
    composeAll(&centres_, &centre_ok_);
  }
}

}  // namespace sepmon::perception
