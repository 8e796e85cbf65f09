// The SoA capsule kernels against the geometry module's scalar closed form.
#include "sepmon/monitor/pmu_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sepmon/geometry/body_model.hpp"
#include "sepmon/geometry/capsule_distance.hpp"

namespace sepmon::monitor::pmu {
namespace {

struct Soa {
  std::vector<double> ax, ay, az, bx, by, bz;
  explicit Soa(int n) : ax(n), ay(n), az(n), bx(n), by(n), bz(n) {}
  void set(int i, const Vec3& a, const Vec3& b) {
    ax[i] = a.x(), ay[i] = a.y(), az[i] = a.z(), bx[i] = b.x(), by[i] = b.y(), bz[i] = b.z();
  }
  SegmentBlock block() const {
    return {ax.data(), ay.data(), az.data(), bx.data(), by.data(), bz.data()};
  }
};

// A segment block prepared for the pair kernel (owns the core arrays).
struct Core {
  std::vector<double> d;
  CoreBlock block;
  Core(const Soa& s, int n) : d(5 * static_cast<std::size_t>(n)) {
    double* p = d.data();
    prepareCore(s.block(), n, p, p + n, p + 2 * n, p + 3 * n, p + 4 * n);
    block = {s.ax.data(), s.ay.data(), s.az.data(), p, p + n, p + 2 * n, p + 3 * n, p + 4 * n};
  }
};

TEST(PmuKernelTest, MatchesTheScalarClosedFormOnRandomAndDegenerateSegments) {
  constexpr int n = 4000;
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rnd = [&] { return Vec3(u(gen), u(gen), u(gen)); };
  Soa s1(n), s2(n);
  std::vector<double> expected(n);
  for (int i = 0; i < n; ++i) {
    Vec3 a1 = rnd(), b1 = rnd(), a2 = rnd(), b2 = rnd();
    if (i % 5 == 1) b1 = a1;                                      // first a point
    if (i % 7 == 2) b2 = a2;                                      // second a point
    if (i % 11 == 3) b1 = a1, b2 = a2;                            // two points
    if (i % 13 == 4) b2 = a2 + 0.7 * (b1 - a1);                   // exactly parallel
    if (i % 17 == 5) b2 = a2 + (b1 - a1) + 1e-9 * rnd();          // nearly parallel
    if (i % 19 == 6) a2 = a1 + 0.3 * (b1 - a1), b2 = b1 + rnd();  // touching cores
    s1.set(i, a1, b1);
    s2.set(i, a2, b2);
    expected[i] = std::sqrt(geometry::closestSegmentSegment(a1, b1, a2, b2).distance_sq);
  }
  std::vector<double> dmin(n, std::numeric_limits<double>::infinity());
  accumulatePairMinimum(Core(s1, n).block, Core(s2, n).block, 0.0, n, dmin.data());
  double worst = 0.0;
  double worst_near_parallel = 0.0;
  for (int i = 0; i < n; ++i) {
    double& w = i % 17 == 5 ? worst_near_parallel : worst;
    w = std::max(w, std::fabs(dmin[i] - expected[i]));
    // The scalar twin runs the same formula.
    const double twin =
        segmentDistance(Vec3(s1.ax[i], s1.ay[i], s1.az[i]), Vec3(s1.bx[i], s1.by[i], s1.bz[i]),
                        Vec3(s2.ax[i], s2.ay[i], s2.az[i]), Vec3(s2.bx[i], s2.by[i], s2.bz[i]));
    EXPECT_NEAR(twin, dmin[i], 1e-12) << i;
  }
  // Same algorithm and thresholds as the geometry module; only the rounding differs (FMA,
  // a reciprocal instead of a division): a few ulp of the O(1 m) coordinates.
  EXPECT_LT(worst, 1e-12);
  // Nearly parallel (sin θ ≈ 1e-9): the line solve is ill-conditioned and either code may
  // take the parallel branch (s = 0), which misses the minimum by up to L·sin θ ≈ 2e-9 m.
  EXPECT_LT(worst_near_parallel, 1e-8);
}

TEST(PmuKernelTest, KeepsTheRunningMinimumAndSubtractsTheRadii) {
  Soa s1(2), s2(2);
  // Points 1 m apart (radius sum 0.25 → 0.75) and crossing segments 0.5 m apart (→ 0.25).
  s1.set(0, Vec3(0, 0, 0), Vec3(0, 0, 0));
  s2.set(0, Vec3(1, 0, 0), Vec3(1, 0, 0));
  s1.set(1, Vec3(-1, 0, 0), Vec3(1, 0, 0));
  s2.set(1, Vec3(0, -1, 0.5), Vec3(0, 1, 0.5));
  std::vector<double> dmin{0.5, 10.0};
  accumulatePairMinimum(Core(s1, 2).block, Core(s2, 2).block, 0.25, 2, dmin.data());
  EXPECT_DOUBLE_EQ(dmin[0], 0.5);  // the running minimum was smaller
  EXPECT_DOUBLE_EQ(dmin[1], 0.25);
}

TEST(PmuKernelTest, ExtensionEndsMatchTheHumanCapsulesOfTheBodyModel) {
  // A skeleton with one distal extension (a hand continuing the forearm by 0.16 m).
  const geometry::Skeleton skeleton(geometry::PoseModel::kBody25, {"elbow", "wrist"},
                                    {geometry::Segment{"hand", 0, 1, 0.05, 0.16}});
  std::mt19937_64 gen(3);
  std::normal_distribution<double> g(0.0, 0.3);
  constexpr int n = 64;
  Soa ab(n);
  std::vector<double> ex(n), ey(n), ez(n);
  std::vector<geometry::Capsule> expected(n);
  for (int i = 0; i < n; ++i) {
    const Vec3 a(g(gen), g(gen), g(gen)), b(g(gen), g(gen), g(gen));
    ab.set(i, a, b);
    expected[i] = geometry::buildHumanCapsules(skeleton, {a, b}, {true, true}).capsules.at(0);
  }
  extensionEnds(ab.block(), 0.16, n, ex.data(), ey.data(), ez.data());
  for (int i = 0; i < n; ++i) {
    EXPECT_LT((Vec3(ex[i], ey[i], ez[i]) - expected[i].b).norm(), 1e-15) << i;
    EXPECT_EQ(Vec3(ab.bx[i], ab.by[i], ab.bz[i]), expected[i].a);
  }
  // Coincident ends: no direction, the end stays at b.
  Soa same(1);
  same.set(0, Vec3(1, 2, 3), Vec3(1, 2, 3));
  extensionEnds(same.block(), 0.16, 1, ex.data(), ey.data(), ez.data());
  EXPECT_EQ(Vec3(ex[0], ey[0], ez[0]), Vec3(1, 2, 3));
}

TEST(PmuKernelTest, AffineDrawsApplyTheFactorWithinTheRadiusAndNormsAreTakenPerChunk) {
  Mat3 L;
  L << 0.02, 0, 0, 0.005, 0.01, 0, -0.003, 0.002, 0.03;
  const Vec3 mean(0.1, -0.2, 1.3);
  const std::vector<double> z0{0.0, 1.0, 4.0}, z1{0.0, -2.0, 4.0}, z2{0.0, 0.5, 4.0};
  std::vector<double> x(3), y(3), z(3);
  // Radius 5: |z| = 0 and 2.29 are kept, |z| = 6.93 is clamped to 5 along its direction.
  affineDraws(mean, L, z0.data(), z1.data(), z2.data(), 5.0, 3, x.data(), y.data(), z.data());
  for (int i = 0; i < 3; ++i) {
    const Vec3 zi(z0[i], z1[i], z2[i]);
    const Vec3 used = zi.norm() > 5.0 ? Vec3(zi * (5.0 / zi.norm())) : zi;
    const Vec3 expected = mean + L * used;
    EXPECT_LT((Vec3(x[i], y[i], z[i]) - expected).norm(), 1e-15);  // ≈ 4 ulp of 1.3 m
  }
  EXPECT_GT((Vec3(x[2], y[2], z[2]) - (mean + L * Vec3(4, 4, 4))).norm(), 0.01);
  // largestSquaredNorm on 2 normals per trial, 20 trials (two chunks): trial i has
  // z = (i/4, −i/8), so |z|² = i²·(1/16 + 1/64); chunk 0 ends at trial 15, chunk 1 at 19.
  const int n = 20;
  std::vector<double> zz(2 * n);
  for (int i = 0; i < n; ++i) zz[i] = i / 4.0, zz[n + i] = -i / 8.0;
  double chunks[2] = {-1.0, -1.0};
  const auto sq = [](int i) { return i * i * (1.0 / 16 + 1.0 / 64); };
  EXPECT_DOUBLE_EQ(largestSquaredNorm(zz.data(), 2, n, n, chunks), sq(19));
  EXPECT_DOUBLE_EQ(chunks[0], sq(15));
  EXPECT_DOUBLE_EQ(chunks[1], sq(19));
}

TEST(PmuKernelTest, LinearEndpointAddsTheGainsOfEveryNormal) {
  const std::vector<double> J{0.5, -1.0, 2.0};
  const std::vector<double> z{1.0, 2.0, 3.0, 4.0, -1.0, 0.0};  // ld = 2, two trials
  std::vector<double> x(2);
  linearEndpoint(0.25, J.data(), 3, z.data(), 2, 2, x.data());
  EXPECT_DOUBLE_EQ(x[0], 0.25 + 0.5 * 1.0 - 1.0 * 3.0 + 2.0 * -1.0);
  EXPECT_DOUBLE_EQ(x[1], 0.25 + 0.5 * 2.0 - 1.0 * 4.0 + 2.0 * 0.0);
}

}  // namespace
}  // namespace sepmon::monitor::pmu
