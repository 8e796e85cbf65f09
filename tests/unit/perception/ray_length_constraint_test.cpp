// The bone-length check of one-camera keypoints: a depth that agrees with the neighbours stays,
// a depth returned by something in front of the joint is replaced by where the ray meets the
// bones' spheres (behind the visible surface), and a ray that no bone can reach is rejected.
// Geometry of an arm seen along the ray: camera at the origin looking along +x, shoulder and
// wrist measured by two cameras, the elbow by this one only.
#include "sepmon/perception/ray_length_constraint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sepmon::perception {
namespace {

const Vec3 kOrigin = Vec3::Zero();
const Vec3 kDir = Vec3::UnitX();
const Vec3 kElbow(2.5, 0.0, 0.0);           // true joint centre on the ray
const Vec3 kShoulder(2.6, 0.0, 0.28);       // upper arm 0.298 m, nearly across the ray
const Vec3 kWrist(2.5 - 0.26, 0.0, -0.07);  // forearm 0.269 m pointing at the camera
constexpr double kSigmaBone = 0.01;         // m, length spread + neighbour position

std::vector<RayAnchor> arm() {
  return {{kShoulder, (kShoulder - kElbow).norm(), kSigmaBone},
          {kWrist, (kWrist - kElbow).norm(), kSigmaBone}};
}

TEST(RayLengthConstraintTest, ADepthThatAgreesWithTheBonesIsCombinedWithThem) {
  RayDepth out;
  const RayDepth measured{2.53, 0.02};
  ASSERT_EQ(constrainOnRay(kOrigin, kDir, measured, 2.4, arm(), {}, &out),
            RayConstraintResult::kConsistent);
  // Weighted: between the measurement and the bones' crossing (2.5), nearer the more certain
  // bones, and more certain than either alone.
  EXPECT_LT(out.t, measured.t);
  EXPECT_GT(out.t, kElbow.x());
  EXPECT_LT(out.sigma, measured.sigma);
  // Without bones' information along the ray the measurement alone decides: an anchor whose
  // bone is perpendicular to the ray (dr/dt = 0) changes nothing.
  const Vec3 side(2.53, 0.3, 0.0);
  ASSERT_EQ(constrainOnRay(kOrigin, kDir, measured, 2.4, {{side, 0.3, kSigmaBone}}, {}, &out),
            RayConstraintResult::kConsistent);
  EXPECT_NEAR(out.t, measured.t, 1e-9);
  EXPECT_NEAR(out.sigma, measured.sigma, 1e-9);
}

TEST(RayLengthConstraintTest, NoAnchorLeavesTheMeasurement) {
  RayDepth out;
  EXPECT_EQ(constrainOnRay(kOrigin, kDir, {2.0, 0.02}, 1.9, {}, {}, &out),
            RayConstraintResult::kNoAnchor);
}

TEST(RayLengthConstraintTest, ADepthFromTheHandInFrontIsMovedBehindIt) {
  // The depth image saw the hand 0.25 m in front of the elbow; the joint must lie behind it.
  const RayDepth measured{2.25, 0.02};
  const double t_min = measured.t - 3 * measured.sigma;
  RayDepth out;
  ASSERT_EQ(constrainOnRay(kOrigin, kDir, measured, t_min, arm(), {}, &out),
            RayConstraintResult::kMoved);
  // Both spheres' far crossings meet near the true elbow; the shoulder's near crossing (in
  // front of the hand) is excluded by t_min. Within 3 of its own standard deviations.
  EXPECT_NEAR(out.t, kElbow.x(), 3 * out.sigma);
  EXPECT_GT(out.sigma, 0.0);
  EXPECT_LT(out.sigma, 0.05);
}

TEST(RayLengthConstraintTest, ARayNoBoneReachesIsRejected) {
  // The neighbours are 0.5 m off the ray, the bones 0.3 m long: no point of the ray fits.
  const std::vector<RayAnchor> far = {{Vec3(2.5, 0.5, 0.0), 0.3, kSigmaBone}};
  RayDepth out;
  EXPECT_EQ(constrainOnRay(kOrigin, kDir, {2.2, 0.02}, 2.1, far, {}, &out),
            RayConstraintResult::kRejected);
}

TEST(RayLengthConstraintTest, TwoFittingPlacesGiveTheirMidpointAndASpreadCoveringBoth) {
  // One anchor beside the ray: its sphere crosses the ray at 2.45 and 2.55, both behind the
  // visible surface at 2.0 (what returned the depth lies in front of both).
  const Vec3 a(2.5, 0.0, 0.2);
  const double L = std::hypot(0.05, 0.2);
  RayDepth out;
  ASSERT_EQ(constrainOnRay(kOrigin, kDir, {2.0, 0.02}, 1.94, {{a, L, kSigmaBone}}, {}, &out),
            RayConstraintResult::kMoved);
  EXPECT_NEAR(out.t, 2.5, 1e-6);
  // Half the distance between the crossings, with each crossing's own σ = σ_L / |dr/dt|
  // (|dr/dt| = 0.05 / L = 0.243): hypot(0.05, 0.041).
  EXPECT_NEAR(out.sigma, std::hypot(0.05, kSigmaBone * L / 0.05), 1e-6);
  // A tighter limit than the ambiguity: no estimate.
  RayConstraintConfig tight;
  tight.max_sigma_m = 0.05;
  EXPECT_EQ(constrainOnRay(kOrigin, kDir, {2.0, 0.02}, 1.94, {{a, L, kSigmaBone}}, tight, &out),
            RayConstraintResult::kRejected);
}

TEST(RayLengthConstraintTest, TheMovedDepthsSpreadAsItsStandardDeviationSays) {
  // Noisy neighbour positions (isotropic σ per axis) and lengths: the spread of the placed
  // depths against the σ_t the constraint reports. N = 4000: the sample standard deviation's
  // relative standard error is 1/sqrt(2N) = 1.1 %; the linearisation of the sphere crossing
  // adds a few per cent at these angles, so 10 % is the tolerance.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  const double sigma_pos = 0.006, sigma_len = 0.006;
  const double sigma_anchor = std::sqrt(sigma_len * sigma_len + sigma_pos * sigma_pos);
  constexpr int kN = 4000;
  double sum = 0, sum2 = 0, reported = 0;
  int moved = 0;
  for (int i = 0; i < kN; ++i) {
    std::vector<RayAnchor> anchors;
    for (const Vec3& p : {kShoulder, kWrist}) {
      const Vec3 noisy = p + sigma_pos * Vec3(n01(rng), n01(rng), n01(rng));
      anchors.push_back({noisy, (p - kElbow).norm() + sigma_len * n01(rng), sigma_anchor});
    }
    RayDepth out;
    if (constrainOnRay(kOrigin, kDir, {2.25, 0.02}, 2.19, anchors, {}, &out) !=
        RayConstraintResult::kMoved)
      continue;
    ++moved;
    sum += out.t;
    sum2 += out.t * out.t;
    reported += out.sigma;
  }
  ASSERT_GT(moved, kN * 99 / 100);  // a 3-sigma gate keeps ≈ 99.5 % of the draws
  const double mean = sum / moved;
  const double sd = std::sqrt(sum2 / moved - mean * mean);
  EXPECT_NEAR(mean, kElbow.x(), 4 * sd / std::sqrt(moved));  // 4 standard errors
  EXPECT_NEAR(sd, reported / moved, 0.10 * sd);
}

}  // namespace
}  // namespace sepmon::perception
