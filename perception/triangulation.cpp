#include "sepmon/perception/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>

#include "sepmon/perception/pixel_projection.hpp"

namespace sepmon::perception {
namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;

// Residual (pixels / sigma) and its Jacobian for one 2D view; false behind the camera.
bool reprojection(const Camera& camera, const ViewObservation& v, const Vec3& p_world, Vec2* r,
                  Mat23* J) {
  const Mat3 R_cw = camera.T_world_camera.linear().transpose();
  const Vec3 p = R_cw * (p_world - camera.T_world_camera.translation());
  if (p.z() <= 1e-3) return false;
  const double iz = 1.0 / p.z();
  const Vec2 xn(p.x() * iz, p.y() * iz);
  *r = (normalizedToPixel(camera.intrinsics, xn) - v.pixel_px) / v.sigma_px;
  Mat23 dxn_dp;
  dxn_dp << iz, 0.0, -p.x() * iz * iz, 0.0, iz, -p.y() * iz * iz;
  *J = pixelJacobian(camera.intrinsics, xn) * dxn_dp * R_cw / v.sigma_px;
  return true;
}

// The depth evidence of a view: its depth_m / sigma_depth_m, or, when those are not set, the
// z and its standard deviation of the lifted point in that camera.
void viewDepth(const Camera& cam, const ViewObservation& v, Vec3* axis, double* z, double* sigma) {
  *axis = cam.T_world_camera.linear().col(2);
  if (v.sigma_depth_m > 0.0) {
    *z = v.depth_m;
    *sigma = v.sigma_depth_m;
    return;
  }
  *z = axis->dot(v.p_lifted_world - cam.T_world_camera.translation());
  *sigma = std::sqrt(std::max(0.0, axis->dot(v.cov_lifted_world * *axis)));
}

// Normal equations at p: H = J^T W J, g = J^T W r, chi2 = r^T W r.
bool normalEquations(const std::vector<Camera>& cameras, const std::vector<ViewObservation>& views,
                     const std::vector<bool>& use_2d, const std::vector<bool>& use_depth,
                     bool lifted_points, const Vec3& p, Mat3* H, Vec3* g, double* chi2) {
  H->setZero();
  g->setZero();
  *chi2 = 0.0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ViewObservation& v = views[i];
    if (use_2d[i]) {
      Vec2 r;
      Mat23 J;
      if (!reprojection(cameras[static_cast<std::size_t>(v.camera)], v, p, &r, &J)) return false;
      *H += J.transpose() * J;
      *g += J.transpose() * r;
      *chi2 += r.squaredNorm();
    }
    if (use_depth[i] && !lifted_points) {
      // Depth along the camera's optical axis: one residual.
      const Camera& cam = cameras[static_cast<std::size_t>(v.camera)];
      Vec3 axis;
      double z, sigma;
      viewDepth(cam, v, &axis, &z, &sigma);
      if (!(sigma > 0.0)) return false;
      const double r = (axis.dot(p - cam.T_world_camera.translation()) - z) / sigma;
      const Vec3 J = axis / sigma;
      *H += J * J.transpose();
      *g += J * r;
      *chi2 += r * r;
    } else if (use_depth[i]) {
      const Mat3 info = v.cov_lifted_world.inverse();
      const Vec3 e = p - v.p_lifted_world;
      *H += info;
      *g += info * e;
      *chi2 += e.dot(info * e);
    }
  }
  return true;
}

int count(const std::vector<bool>& mask) {
  int n = 0;
  for (bool b : mask) n += b ? 1 : 0;
  return n;
}

}  // namespace

bool triangulateDlt(const std::vector<Camera>& cameras, const std::vector<ViewObservation>& views,
                    Vec3* p_world) {
  if (views.size() < 2) return false;
  // Normal matrix A^T A of the stacked DLT rows (4×4: no allocation); its smallest
  // eigenvector is the homogeneous point.
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  for (const ViewObservation& v : views) {
    assert(v.camera >= 0 && v.camera < static_cast<int>(cameras.size()));
    const Camera& cam = cameras[static_cast<std::size_t>(v.camera)];
    const Eigen::Matrix<double, 3, 4> P = cam.T_world_camera.inverse().matrix().topRows<3>();
    const Vec2 xn = pixelToNormalized(cam.intrinsics, v.pixel_px);
    const double w = 1.0 / v.sigma_px;  // weaker detections count less
    const Eigen::RowVector4d r0 = w * (xn.x() * P.row(2) - P.row(0));
    const Eigen::RowVector4d r1 = w * (xn.y() * P.row(2) - P.row(1));
    AtA += r0.transpose() * r0 + r1.transpose() * r1;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(AtA);
  const Eigen::Vector4d X = eig.eigenvectors().col(0);
  if (std::abs(X(3)) < 1e-12) return false;
  const Vec3 p = X.head<3>() / X(3);
  for (const ViewObservation& v : views) {
    const Camera& cam = cameras[static_cast<std::size_t>(v.camera)];
    if ((cam.T_world_camera.inverse() * p).z() <= 1e-3) return false;
  }
  *p_world = p;
  return true;
}

bool refineKeypoint(const std::vector<Camera>& cameras, const std::vector<ViewObservation>& views,
                    const std::vector<bool>& use_2d, const std::vector<bool>& use_depth,
                    const TriangulationConfig& config, Vec3* p_world, Mat3* cov_world, double* chi2,
                    bool lifted_points) {
  assert(use_2d.size() == views.size() && use_depth.size() == views.size());
  Vec3 p = *p_world;
  Mat3 H;
  Vec3 g;
  for (int it = 0; it < config.max_iterations; ++it) {
    if (!normalEquations(cameras, views, use_2d, use_depth, lifted_points, p, &H, &g, chi2))
      return false;
    const Eigen::LLT<Mat3> llt(H);
    if (llt.info() != Eigen::Success) return false;
    const Vec3 step = llt.solve(-g);
    p += step;
    if (step.norm() < config.step_tolerance_m) break;
  }
  if (!normalEquations(cameras, views, use_2d, use_depth, lifted_points, p, &H, &g, chi2))
    return false;
  const Eigen::LLT<Mat3> llt(H);
  if (llt.info() != Eigen::Success || !p.allFinite()) return false;
  *p_world = p;
  *cov_world = llt.solve(Mat3::Identity());
  return true;
}

TriangulatedPoint triangulateKeypoint(const std::vector<Camera>& cameras,
                                      const std::vector<ViewObservation>& views,
                                      const TriangulationConfig& config, std::vector<bool>& use_2d,
                                      std::vector<bool>& use_depth) {
  TriangulatedPoint out;
  const std::size_t n = views.size();
  use_2d.assign(n, false);
  use_depth.assign(n, false);

  // Depth-only estimate: the lifted points of all views that agree with the most confident.
  auto depthOnly = [&]() {
    int best = -1;
    for (std::size_t i = 0; i < n; ++i) {
      if (views[i].has_depth &&
          (best < 0 || views[i].confidence > views[static_cast<std::size_t>(best)].confidence)) {
        best = static_cast<int>(i);
      }
    }
    if (best < 0) return;
    const ViewObservation& b = views[static_cast<std::size_t>(best)];
    use_2d.assign(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      if (!views[i].has_depth) continue;
      const Vec3 e = views[i].p_lifted_world - b.p_lifted_world;
      const Mat3 S = views[i].cov_lifted_world + b.cov_lifted_world;
      use_depth[i] = static_cast<int>(i) == best || e.dot(S.ldlt().solve(e)) <= config.gate_lifted;
    }
    Vec3 p = b.p_lifted_world;
    if (!refineKeypoint(cameras, views, use_2d, use_depth, config, &p, &out.cov_world, &out.chi2,
                        /*lifted_points=*/true)) {
      return;
    }
    out.p_world = p;
    out.valid = true;
    out.depth_used = count(use_depth);
    out.views_2d = 0;
    out.source = KeypointSource::kLifted;
    if (out.depth_used == 1) out.camera = b.camera;
    double c = 0.0;
    for (std::size_t i = 0; i < n; ++i) c += use_depth[i] ? views[i].confidence : 0.0;
    out.confidence = c / out.depth_used;
  };

  if (n < 2) {
    if (config.use_depth) depthOnly();
    return out;
  }
  Vec3 p;
  if (!triangulateDlt(cameras, views, &p)) {
    if (config.use_depth) depthOnly();
    return out;
  }
  use_2d.assign(n, true);
  Mat3 cov;
  double chi2 = 0.0;
  bool ok = refineKeypoint(cameras, views, use_2d, use_depth, config, &p, &cov, &chi2);
  // With three or more views and an inconsistent one: the view pair whose solution has the
  // most consistent views (ties: the smaller chi2), then a refit on those (a small RANSAC
  // over every pair).
  auto consistent = [&](const Vec3& q, double* sum) {
    int inliers = 0;
    *sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      Vec2 r;
      Mat23 J;
      const bool in_front =
          reprojection(cameras[static_cast<std::size_t>(views[i].camera)], views[i], q, &r, &J);
      use_depth[i] = in_front && r.squaredNorm() <= config.gate_2d;  // scratch: inlier mask
      if (use_depth[i]) {
        ++inliers;
        *sum += r.squaredNorm();
      }
    }
    return inliers;
  };
  double sum = 0.0;
  if (ok && n >= 3 && n <= 32 && consistent(p, &sum) < static_cast<int>(n)) {
    int best_inliers = 0;
    double best_sum = 0.0;
    std::uint32_t best_mask = 0;
    bool ambiguous = false;
    const Vec3 start = p;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        use_2d.assign(n, false);
        use_2d[i] = use_2d[j] = true;
        use_depth.assign(n, false);
        Vec3 q = start;
        Mat3 c;
        double x2;
        if (!refineKeypoint(cameras, views, use_2d, use_depth, config, &q, &c, &x2)) continue;
        const int inliers = consistent(q, &sum);
        std::uint32_t mask = 0;
        for (std::size_t k = 0; k < n; ++k) mask |= use_depth[k] ? (1u << k) : 0u;
        if (inliers > best_inliers || (inliers == best_inliers && sum < best_sum)) {
          // Another view set as large as the best: two incompatible explanations.
          ambiguous = inliers == best_inliers && mask != best_mask;
          best_inliers = inliers;
          best_sum = sum;
          best_mask = mask;
        } else if (inliers == best_inliers && mask != best_mask) {
          ambiguous = true;
        }
      }
    }
    for (std::size_t k = 0; k < n; ++k) use_2d[k] = (best_mask >> k) & 1u;
    use_depth.assign(n, false);
    // A wrong detection shifted along an epipolar line is consistent with one other view:
    // then two view sets explain the data equally and the 2D evidence cannot decide.
    ok = best_inliers >= 2 && !ambiguous &&
         refineKeypoint(cameras, views, use_2d, use_depth, config, &p, &cov, &chi2);
  }
  use_depth.assign(n, false);
  if (!ok || (count(use_2d) == 2 && chi2 > config.gate_pair)) {
    if (config.use_depth) depthOnly();  // the rays miss each other: a wrong detection
    return out;
  }
  if (config.use_depth) {
    const Vec3 p2d = p;
    for (std::size_t i = 0; i < n; ++i) {
      if (!views[i].has_depth) continue;
      // The 2D solution's depth in this camera vs the lifted depth, with both variances.
      const Camera& cam = cameras[static_cast<std::size_t>(views[i].camera)];
      Vec3 axis;
      double z, sigma;
      viewDepth(cam, views[i], &axis, &z, &sigma);
      const double e = axis.dot(p2d - cam.T_world_camera.translation()) - z;
      const double var = sigma * sigma + axis.dot(cov * axis);
      use_depth[i] = sigma > 0.0 && e * e <= config.gate_depth * var;
    }
    if (count(use_depth) > 0) {
      Mat3 cov_fused;
      double chi2_fused;
      if (refineKeypoint(cameras, views, use_2d, use_depth, config, &p, &cov_fused, &chi2_fused)) {
        cov = cov_fused;
        chi2 = chi2_fused;
      } else {
        p = p2d;
        use_depth.assign(n, false);
      }
    }
  }
  out.p_world = p;
  out.cov_world = cov;
  out.chi2 = chi2;
  out.valid = true;
  out.views_2d = count(use_2d);
  out.depth_used = count(use_depth);
  out.source = out.depth_used > 0 ? KeypointSource::kFused : KeypointSource::kTriangulated;
  double c = 0.0;
  for (std::size_t i = 0; i < n; ++i) c += use_2d[i] ? views[i].confidence : 0.0;
  out.confidence = c / out.views_2d;
  return out;
}

}  // namespace sepmon::perception
