// PmuEngine: input validation, the nominal answer against the geometry module, and the
// degenerate cases (no human, exact inputs).
#include "sepmon/monitor/pmu_engine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "pmu_test_support.hpp"
#include "sepmon/geometry/human_robot_distance.hpp"

namespace sepmon::monitor {
namespace {

using test::personInput;
using test::standingPerson;
using test::testArm;

TEST(PmuEngineTest, RejectsBadOptionsAndInputsNamingTheField) {
  const geometry::RobotModel arm = testArm();
  PmuOptions bad;
  bad.trials = 1;
  EXPECT_THROW(PmuEngine(arm, bad), std::invalid_argument);
  bad = PmuOptions{};
  bad.robot = RobotPerturbation::kExactFk;  // the fast engine is linearised only
  EXPECT_THROW(PmuEngine(arm, bad), std::invalid_argument);
  bad = PmuOptions{};
  bad.coverage = 1.0;
  EXPECT_THROW(PmuEngine(arm, bad), std::invalid_argument);
  bad = PmuOptions{};
  bad.link_trials = -1;
  EXPECT_THROW(PmuEngine(arm, bad), std::invalid_argument);
  bad = PmuOptions{};
  bad.link_trials = 10;  // too few for a 95 % interval
  EXPECT_THROW(PmuEngine(arm, bad), std::invalid_argument);
  EXPECT_EQ(pmuEngineFromString("fcl"), PmuEngineKind::kFcl);
  EXPECT_THROW(pmuEngineFromString("gjk"), std::invalid_argument);

  PmuOptions options;
  options.trials = 1000;
  PmuEngine engine(arm, options);
  PmuResult out;
  const VecX q = VecX::Zero(3);
  PmuInput in = personInput(standingPerson(0.8, 0.0), 0.01, q, 0.001);
  in.p.pop_back();
  EXPECT_THROW(engine.compute(in, 0.1, 0, out), std::invalid_argument);
  in = personInput(standingPerson(0.8, 0.0), 0.01, q, 0.001);
  in.cov[3](0, 1) = 1e-4;  // not symmetric
  try {
    engine.compute(in, 0.1, 0, out);
    ADD_FAILURE() << "asymmetric covariance accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("RElbow"), std::string::npos) << e.what();
  }
  in = personInput(standingPerson(0.8, 0.0), 0.01, q, 0.001);
  in.cov[2] = Mat3::Identity() * -1e-4;  // negative definite
  EXPECT_THROW(engine.compute(in, 0.1, 0, out), std::invalid_argument);
  in = personInput(standingPerson(0.8, 0.0), 0.01, q, 0.001);
  in.sigma_q[1] = -0.1;
  EXPECT_THROW(engine.compute(in, 0.1, 0, out), std::invalid_argument);
  in = personInput(standingPerson(0.8, 0.0), 0.01, VecX::Zero(2), 0.001);
  EXPECT_THROW(engine.compute(in, 0.1, 0, out), std::invalid_argument);
  in = personInput(standingPerson(0.8, 0.0), 0.01, q, 0.001);
  EXPECT_THROW(engine.compute(in, std::nan(""), 0, out), std::invalid_argument);
}

TEST(PmuEngineTest, NominalMinimaAndWitnessesMatchTheGeometryModule) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 1000;
  PmuEngine engine(arm, options);
  VecX q(3);
  q << 0.4, -0.3, 0.5;
  const PmuInput in = personInput(standingPerson(0.7, 0.1, 0.3), 0.01, q, 0.001);
  PmuResult out;
  engine.compute(in, 0.1, 3, out);
  ASSERT_TRUE(out.has_distance);

  // Reference: the geometry module's closed form on the links' bounding capsules.
  geometry::RobotState state(arm);
  geometry::forwardKinematics(arm, state, q);
  const geometry::HumanCapsules human = geometry::buildHumanCapsules(*in.skeleton, in.p, in.valid);
  geometry::HumanRobotDistance ref;
  geometry::DistanceEngine(arm, geometry::RobotGeometry::kCapsules).compute(state, human, ref);
  ASSERT_EQ(out.links.size(), ref.links.size());
  for (std::size_t l = 0; l < ref.links.size(); ++l)
    EXPECT_NEAR(out.links[l].nominal, ref.links[l].distance, 1e-12) << l;
  EXPECT_NEAR(out.global.nominal, ref.distance, 1e-12);
  EXPECT_EQ(out.closest_link, ref.closest);
  EXPECT_EQ(out.closest_segment, ref.links[static_cast<std::size_t>(ref.closest)].segment);
  EXPECT_LT((out.p_robot - ref.links[static_cast<std::size_t>(ref.closest)].p_robot).norm(), 1e-9);
  EXPECT_LT((out.p_human - ref.links[static_cast<std::size_t>(ref.closest)].p_human).norm(), 1e-9);
  EXPECT_NEAR((out.p_robot - out.p_human).norm(), out.global.nominal, 1e-12);
  EXPECT_EQ(out.trials, 1000);
  std::size_t capsules = 0;
  for (int l : engine.links()) capsules += arm.links()[l].bounding_capsules.size();
  EXPECT_EQ(out.pairs_total, static_cast<int>(human.capsules.size() * capsules));
}

TEST(PmuEngineTest, WithoutAnyPresentSegmentThereIsNoDistance) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 100;
  PmuEngine engine(arm, options);
  PmuInput in = personInput(standingPerson(0.8, 0.0), 0.01, VecX::Zero(3), 0.0);
  in.valid.assign(in.valid.size(), false);
  PmuResult out;
  out.has_distance = true;
  engine.compute(in, 0.1, 0, out);
  EXPECT_FALSE(out.has_distance);
  EXPECT_EQ(out.pairs_total, 0);
}

TEST(PmuEngineTest, ExactInputsGiveAPointMassAtTheNominalDistance) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 500;
  PmuEngine engine(arm, options);
  const PmuInput in = personInput(standingPerson(0.8, 0.0), 0.0, VecX::Zero(3), 0.0);
  PmuResult out;
  engine.compute(in, 0.1, 0, out);
  ASSERT_TRUE(out.has_distance);
  EXPECT_EQ(out.inputs_total, 0);
  EXPECT_DOUBLE_EQ(out.global.mean, out.global.nominal);
  EXPECT_EQ(out.global.u, 0.0);
  EXPECT_EQ(out.global.lo, out.global.hi);
  EXPECT_EQ(out.guf.u, 0.0);
  EXPECT_TRUE(out.guf.validated);
  // λ below the distance: no violation and no spread: the tail estimate says 0.
  EXPECT_EQ(out.global.p_violation, 0.0);
}

TEST(PmuEngineTest, KeepsTheSamplesInTrialOrderWhenAsked) {
  const geometry::RobotModel arm = testArm();
  PmuOptions options;
  options.trials = 700;  // two full blocks and a partial one
  options.keep_samples = true;
  PmuEngine engine(arm, options);
  const PmuInput in = personInput(standingPerson(0.75, 0.0), 0.01, VecX::Zero(3), 0.002);
  PmuResult out;
  engine.compute(in, 0.1, 11, out);
  ASSERT_EQ(engine.globalSamples().size(), 700u);
  // Trial order, not sorted; the global sample is the minimum of the link samples.
  EXPECT_FALSE(std::is_sorted(engine.globalSamples().begin(), engine.globalSamples().end()));
  for (std::size_t t = 0; t < 700; ++t) {
    double m = std::numeric_limits<double>::infinity();
    for (int l = 0; l < 4; ++l) m = std::min(m, engine.linkSamples(l)[t]);
    EXPECT_EQ(engine.globalSamples()[t], m);
  }
}

// Per-link summaries from the first min(link_trials, M) trials; the global one from all M.
TEST(PmuEngineTest, PerLinkSummariesUseTheFirstLinkTrialsOfTheM) {
  const geometry::RobotModel arm = testArm();
  const PmuInput in = personInput(standingPerson(0.75, 0.0), 0.01, VecX::Zero(3), 0.002);
  PmuOptions options;
  options.trials = 3000;
  options.keep_samples = true;
  PmuEngine all(arm, options);
  PmuResult ref;
  all.compute(in, 0.1, 5, ref);
  EXPECT_EQ(ref.link_trials, 3000);

  options.link_trials = 1000;
  PmuEngine subset(arm, options);
  PmuResult out;
  subset.compute(in, 0.1, 5, out);
  EXPECT_EQ(out.link_trials, 1000);
  // Same draws: the global minimum is unchanged, and each link's samples are the first 1000
  // of that link's samples with all M.
  EXPECT_EQ(out.global.mean, ref.global.mean);
  EXPECT_EQ(out.global.u, ref.global.u);
  ASSERT_EQ(out.links.size(), ref.links.size());
  for (std::size_t l = 0; l < out.links.size(); ++l) {
    const auto& a = subset.linkSamples(static_cast<int>(l));
    const auto& b = all.linkSamples(static_cast<int>(l));
    ASSERT_EQ(a.size(), 1000u);
    for (std::size_t t = 0; t < a.size(); ++t) ASSERT_EQ(a[t], b[t]) << "link " << l;
  }

  options.link_trials = 50000;  // more than M: all M
  PmuEngine clamped(arm, options);
  clamped.compute(in, 0.1, 5, out);
  EXPECT_EQ(out.link_trials, 3000);
  for (std::size_t l = 0; l < out.links.size(); ++l) EXPECT_EQ(out.links[l].u, ref.links[l].u);
}

}  // namespace
}  // namespace sepmon::monitor
