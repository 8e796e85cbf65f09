// Per-frame set-up of the PMU model: input validation, covariance factors, the robot's link
// capsules linearised about q̂ (central differences of the FK), nominal pair distances and
// the exact pruning of pairs that cannot be a minimum in any trial inside the k-sigma box.
#include "sepmon/monitor/pmu_frame.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "sepmon/geometry/capsule_distance.hpp"
#include "sepmon/monitor/pmu_sampler.hpp"

namespace sepmon::monitor::pmu {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// FK step of the central differences (rad or m): truncation ~h²·R/6 ≈ 2e-11 m and rounding
// ~ε·R/h ≈ 4e-11 m for a reach R ≈ 2 m.
constexpr double kFkStep = 1e-5;

// Built only when throwing: the per-frame path makes no strings.
std::string keypointLabel(const geometry::Skeleton& skeleton, int k) {
  return "keypoint " + std::to_string(k) + " (" +
         skeleton.keypointNames()[static_cast<std::size_t>(k)] + ")";
}

// L with Σ = L·Lᵀ and ‖L‖₂. Throws unless Σ is finite, symmetric and positive semi-definite.
void factorCovariance(const Mat3& cov, const geometry::Skeleton& skeleton, int keypoint,
                      Mat3& factor, double& spread) {
  if (!cov.allFinite())
    throw std::invalid_argument("PMU: covariance of " + keypointLabel(skeleton, keypoint) +
                                " is not finite");
  const double scale = cov.cwiseAbs().maxCoeff();
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw std::invalid_argument("PMU: covariance of " + keypointLabel(skeleton, keypoint) +
                                " is not symmetric");
  if (scale == 0.0) {
    factor.setZero();
    spread = 0.0;
    return;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(cov);
  const Vec3 lambda = eig.eigenvalues();  // ascending
  if (lambda[0] < -1e-9 * scale)
    throw std::invalid_argument("PMU: covariance of " + keypointLabel(skeleton, keypoint) +
                                " is not positive semi-definite (eigenvalue " +
                                std::to_string(lambda[0]) + " m²)");
  // ‖L‖₂ = √λ_max(Σ) for every factor; the relative 1e-9 covers the eigenvalue's rounding.
  spread = std::sqrt(std::max(lambda[2], 0.0)) * (1.0 + 1e-9);
  const Eigen::LLT<Mat3> llt(cov);
  if (llt.info() == Eigen::Success) {
    factor = llt.matrixL();
  } else {
    factor = eig.eigenvectors() * lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal();
  }
}

}  // namespace

PmuFrameBuilder::PmuFrameBuilder(const geometry::RobotModel& model)
    : model_(&model),
      links_(model.collisionLinks()),
      state_(model),
      state_plus_(model),
      state_minus_(model),
      q_step_(model.nq()) {
  if (model.nq() > kMaxSlotNormals)
    throw std::invalid_argument("PMU: at most " + std::to_string(kMaxSlotNormals) +
                                " joints are supported (the robot has " +
                                std::to_string(model.nq()) + ")");
  for (int l : links_) {
    const geometry::Link& link = model.links()[static_cast<std::size_t>(l)];
    if (link.bounding_capsules.empty())
      throw std::invalid_argument("PMU: collision link '" + link.name +
                                  "' has no bounding capsules");
  }
}

void PmuFrameBuilder::build(const PmuInput& input, const PruneSettings& settings, PmuFrame& frame) {
  if (input.skeleton == nullptr) throw std::invalid_argument("PMU: input has no skeleton");
  const geometry::Skeleton& skeleton = *input.skeleton;
  const auto nk = static_cast<std::size_t>(skeleton.numKeypoints());
  if (skeleton.numKeypoints() > kJointSlot)
    throw std::invalid_argument("PMU: at most " + std::to_string(kJointSlot) +
                                " keypoints are supported");
  if (input.p.size() != nk || input.cov.size() != nk || input.valid.size() != nk)
    throw std::invalid_argument(
        "PMU: " + std::string(geometry::toString(skeleton.model())) + " needs " +
        std::to_string(nk) + " keypoints, covariances and flags, got " +
        std::to_string(input.p.size()) + ", " + std::to_string(input.cov.size()) + ", " +
        std::to_string(input.valid.size()));
  const int nq = model_->nq();
  if (input.q.size() != nq)
    throw std::invalid_argument("PMU: 'q' has " + std::to_string(input.q.size()) +
                                " values, the robot has " + std::to_string(nq));
  if (!input.q.allFinite()) throw std::invalid_argument("PMU: 'q' has a non-finite value");
  if (input.sigma_q.size() != 0 && input.sigma_q.size() != nq)
    throw std::invalid_argument("PMU: 'sigma_q' has " + std::to_string(input.sigma_q.size()) +
                                " values, expected 0 or " + std::to_string(nq));
  for (Eigen::Index j = 0; j < input.sigma_q.size(); ++j)
    if (!std::isfinite(input.sigma_q[j]) || input.sigma_q[j] < 0.0)
      throw std::invalid_argument("PMU: 'sigma_q' must be finite and >= 0");

  ++frame.stamp;
  frame.nq = nq;
  frame.links = static_cast<int>(links_.size());
  frame.q = input.q;
  frame.sigma_q.setZero(nq);
  if (input.sigma_q.size() == nq) frame.sigma_q = input.sigma_q;
  frame.joints_drawn = nq > 0 && frame.sigma_q.maxCoeff() > 0.0;
  frame.joint_bound =
      frame.joints_drawn ? kNormalDrawBound * std::sqrt(static_cast<double>(nq)) : 0.0;

  // Keypoints of present segments, in keypoint order; a map keypoint → term.
  frame.keypoints.clear();
  frame.humans.clear();
  auto usable = [&](int k) {
    const auto i = static_cast<std::size_t>(k);
    return input.valid[i] && input.p[i].allFinite();
  };
  std::vector<int>& term_of = term_of_;
  term_of.assign(nk, -1);
  const auto& segments = skeleton.segments();
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const geometry::Segment& seg = segments[s];
    if (!usable(seg.a) || !usable(seg.b)) continue;
    const Vec3& pa = input.p[static_cast<std::size_t>(seg.a)];
    const Vec3& pb = input.p[static_cast<std::size_t>(seg.b)];
    HumanTerm h;
    h.segment = static_cast<int>(s);
    h.radius = seg.radius;
    h.extension = seg.extension;
    if (seg.isBone()) {
      h.nominal = {pa, pb, seg.radius};
    } else {
      const Vec3 d = pb - pa;
      const double len = d.norm();
      if (!(len > 0.0)) continue;  // no direction: absent, as in buildHumanCapsules
      h.nominal = {pb, pb + (seg.extension / len) * d, seg.radius};
    }
    for (int end : {seg.a, seg.b}) {
      int& t = term_of[static_cast<std::size_t>(end)];
      if (t < 0) {
        t = static_cast<int>(frame.keypoints.size());
        KeypointTerm kt;
        kt.keypoint = end;
        kt.mean = input.p[static_cast<std::size_t>(end)];
        factorCovariance(input.cov[static_cast<std::size_t>(end)], skeleton, end, kt.factor,
                         kt.spread);
        frame.keypoints.push_back(kt);
      }
    }
    h.a = term_of[static_cast<std::size_t>(seg.a)];
    h.b = term_of[static_cast<std::size_t>(seg.b)];
    frame.humans.push_back(h);
  }

  linearise(frame);

  // Pairs grouped by link, with their nominal distances and the nominal minimum.
  frame.pairs.clear();
  frame.link_pairs.assign(links_.size() + 1, 0);
  frame.closest_pair = -1;
  double best = kInf;
  for (std::size_t r = 0; r < frame.robots.size(); ++r) {
    const RobotTerm& rt = frame.robots[r];
    const geometry::Capsule robot{rt.a, rt.b, rt.radius};
    for (std::size_t h = 0; h < frame.humans.size(); ++h) {
      PairTerm p;
      p.robot = static_cast<int>(r);
      p.human = static_cast<int>(h);
      p.nominal = geometry::distance(robot, frame.humans[h].nominal).distance;
      if (p.nominal < best) {
        best = p.nominal;
        frame.closest_pair = static_cast<int>(frame.pairs.size());
      }
      frame.pairs.push_back(p);
    }
    frame.link_pairs[static_cast<std::size_t>(rt.link) + 1] = static_cast<int>(frame.pairs.size());
  }
  for (std::size_t i = 1; i < frame.link_pairs.size(); ++i)
    frame.link_pairs[i] = std::max(frame.link_pairs[i], frame.link_pairs[i - 1]);
  // The blocks' branch-and-bound visits the pairs nearest first (std::sort with the index as
  // tie-break: deterministic and, unlike stable_sort, without a temporary buffer).
  frame.by_nominal.resize(frame.pairs.size());
  std::iota(frame.by_nominal.begin(), frame.by_nominal.end(), 0);
  std::sort(frame.by_nominal.begin(), frame.by_nominal.end(), [&](int i, int j) {
    const double di = frame.pairs[static_cast<std::size_t>(i)].nominal;
    const double dj = frame.pairs[static_cast<std::size_t>(j)].nominal;
    return di < dj || (di == dj && i < j);
  });

  select(settings, true, frame, frame.per_link);
  select(settings, false, frame, frame.global);
}

void PmuFrameBuilder::linearise(PmuFrame& frame) {
  const int nq = frame.nq;
  std::size_t count = 0;
  for (int l : links_)
    count += model_->links()[static_cast<std::size_t>(l)].bounding_capsules.size();
  frame.robots.resize(count);
  geometry::forwardKinematics(*model_, state_, frame.q);
  std::size_t r = 0;
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const geometry::Link& link = model_->links()[static_cast<std::size_t>(links_[i])];
    const Isometry3& T = state_.T_world_link[static_cast<std::size_t>(links_[i])];
    for (std::size_t c = 0; c < link.bounding_capsules.size(); ++c, ++r) {
      RobotTerm& rt = frame.robots[r];
      rt.link = static_cast<int>(i);
      rt.capsule = static_cast<int>(c);
      rt.radius = link.bounding_capsules[c].radius;
      rt.a = T * link.bounding_capsules[c].a;
      rt.b = T * link.bounding_capsules[c].b;
      rt.Ga.setZero(3, nq);
      rt.Gb.setZero(3, nq);
    }
  }
  if (!frame.joints_drawn) {
    for (RobotTerm& rt : frame.robots) rt.spread = 0.0;
    return;
  }
  // Central differences of every capsule endpoint, scaled by σ_q.
  for (int j = 0; j < nq; ++j) {
    if (frame.sigma_q[j] == 0.0) continue;
    q_step_ = frame.q;
    q_step_[j] += kFkStep;
    geometry::forwardKinematics(*model_, state_plus_, q_step_);
    q_step_[j] = frame.q[j] - kFkStep;
    geometry::forwardKinematics(*model_, state_minus_, q_step_);
    const double scale = frame.sigma_q[j] / (2.0 * kFkStep);
    for (RobotTerm& rt : frame.robots) {
      const auto l = static_cast<std::size_t>(links_[static_cast<std::size_t>(rt.link)]);
      const geometry::Capsule& cap =
          model_->links()[l].bounding_capsules[static_cast<std::size_t>(rt.capsule)];
      rt.Ga.col(j) =
          scale * (state_plus_.T_world_link[l] * cap.a - state_minus_.T_world_link[l] * cap.a);
      rt.Gb.col(j) =
          scale * (state_plus_.T_world_link[l] * cap.b - state_minus_.T_world_link[l] * cap.b);
    }
  }
  for (RobotTerm& rt : frame.robots) {
    // ‖G‖₂ = √λ_max(G·Gᵀ), a 3×3 eigenproblem.
    const Mat3 Aa = rt.Ga * rt.Ga.transpose();
    const Mat3 Ab = rt.Gb * rt.Gb.transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> eig;
    eig.computeDirect(Aa, Eigen::EigenvaluesOnly);
    double s = std::sqrt(std::max(eig.eigenvalues()[2], 0.0));
    eig.computeDirect(Ab, Eigen::EigenvaluesOnly);
    s = std::max(s, std::sqrt(std::max(eig.eigenvalues()[2], 0.0)));
    // Frobenius norm ≥ spectral norm: a rounding-proof upper bound when they are close.
    rt.spread = std::min(std::max(rt.Ga.norm(), rt.Gb.norm()), s * (1.0 + 1e-9) + 1e-15);
  }
}

double humanReach(const PmuFrame& frame, const HumanTerm& h, double reach_a, double reach_b) {
  if (!(h.extension > 0.0)) return std::max(reach_a, reach_b);
  // e = b + ext·u with u = (b − a)/|b − a|: |Δu| ≤ min(2, 2·|Δ(b − a)|/|b − a|).
  const double bone = (frame.keypoints[static_cast<std::size_t>(h.a)].mean -
                       frame.keypoints[static_cast<std::size_t>(h.b)].mean)
                          .norm();
  return reach_b + h.extension * std::min(2.0, 2.0 * (reach_a + reach_b) / bone);
}

double pairReach(const PmuFrame& frame, const PairTerm& p, double reach_a, double reach_b,
                 double reach_robot) {
  return reach_robot +
         humanReach(frame, frame.humans[static_cast<std::size_t>(p.human)], reach_a, reach_b);
}

void PmuFrameBuilder::select(const PruneSettings& settings, bool per_link, PmuFrame& frame,
                             Selection& sel) const {
  const std::size_t np = frame.pairs.size();
  sel.pair_kept.assign(np, 1);
  sel.keypoint_kept.assign(frame.keypoints.size(), 0);
  if (settings.enabled && np > 0) {
    // Displacement bound of a pair in every trial: the sampler's hard bounds on ‖z‖ (a
    // keypoint's three normals, the joint vector), so no draw can leave it.
    auto bound = [&](const PairTerm& p) {
      const HumanTerm& h = frame.humans[static_cast<std::size_t>(p.human)];
      return pairReach(frame, p, frame.keypoints[static_cast<std::size_t>(h.a)].hardReach(),
                       frame.keypoints[static_cast<std::size_t>(h.b)].hardReach(),
                       frame.robots[static_cast<std::size_t>(p.robot)].spread * frame.joint_bound);
    };
    // Groups: each link's pairs (per-link minima exact), or all pairs (the global one). A
    // pair is pruned when its smallest distance exceeds the smallest largest distance of its
    // group: then it is not the group's minimum in any trial.
    const int groups = per_link ? frame.links : 1;
    for (int g = 0; g < groups; ++g) {
      const int begin = per_link ? frame.link_pairs[static_cast<std::size_t>(g)] : 0;
      const int end =
          per_link ? frame.link_pairs[static_cast<std::size_t>(g) + 1] : static_cast<int>(np);
      double limit = kInf;
      for (int i = begin; i < end; ++i) {
        const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
        limit = std::min(limit, p.nominal + bound(p));
      }
      limit += kPruneMargin;
      for (int i = begin; i < end; ++i) {
        const PairTerm& p = frame.pairs[static_cast<std::size_t>(i)];
        sel.pair_kept[static_cast<std::size_t>(i)] = p.nominal - bound(p) > limit ? 0 : 1;
      }
    }
  }
  // The keypoints the kept pairs may draw (a block draws one only when a pair needs it).
  for (std::size_t i = 0; i < np; ++i) {
    if (!sel.pair_kept[i]) continue;
    const HumanTerm& h = frame.humans[static_cast<std::size_t>(frame.pairs[i].human)];
    for (int t : {h.a, h.b})
      sel.keypoint_kept[static_cast<std::size_t>(t)] =
          frame.keypoints[static_cast<std::size_t>(t)].constant() ? 0 : 1;
  }
  sel.per_link = per_link;
  sel.pruned = settings.enabled && np > 0;
  sel.pairs_kept = 0;
  for (std::size_t i = 0; i < np; ++i) sel.pairs_kept += sel.pair_kept[i];
  sel.keypoints_kept = 0;
  for (unsigned char d : sel.keypoint_kept) sel.keypoints_kept += d;
}

}  // namespace sepmon::monitor::pmu
