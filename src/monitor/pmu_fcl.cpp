// FCL reference engine: one fcl::distance per pair and trial on fcl::Capsuled shapes placed
// from the block's draws (the fast engine's inputs, value for value).
#include "sepmon/monitor/pmu_fcl.hpp"

#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>
#include <vector>

namespace sepmon::monitor::pmu {
namespace {

constexpr std::size_t B = kBlockTrials;

// fcl::Capsuled is centred on its frame's origin along local z with core length lz. The frame's
// z column is the core direction itself (x, y any orthonormal completion): FCL reads only that
// column, and Quaternion::FromTwoVectors loses ~1e-6 of it for cores nearly antiparallel to z
// (1 + cos θ cancels), which would move the ends by micrometres.
void place(const Vec3& a, const Vec3& b, double radius, fcl::Capsuled& shape,
           fcl::Transform3d& T_world_capsule) {
  const Vec3 d = b - a;
  const double length = d.norm();
  shape.radius = radius;
  shape.lz = length;
  T_world_capsule.setIdentity();
  T_world_capsule.translation() = 0.5 * (a + b);
  if (length > 0.0) {
    const Vec3 z = d / length;
    Eigen::Index axis = 0;
    z.cwiseAbs().minCoeff(&axis);  // the coordinate axis least aligned with z
    const Vec3 x = z.cross(Vec3::Unit(axis)).normalized();
    T_world_capsule.linear().col(0) = x;
    T_world_capsule.linear().col(1) = z.cross(x);
    T_world_capsule.linear().col(2) = z;
  }
}

Vec3 at(const double* x, const double* y, const double* z, int i) { return {x[i], y[i], z[i]}; }

}  // namespace

struct FclBlockEvaluator::Impl {
  const geometry::RobotModel* model = nullptr;
  geometry::RobotState state;
  VecX q;
  std::vector<fcl::Capsuled> robot_shapes, human_shapes;
  AlignedVector<fcl::Transform3d> robot_poses, human_poses;
  fcl::DistanceRequestd request;

  explicit Impl(const geometry::RobotModel& m) : model(&m), state(m), q(m.nq()) {
    request.enable_nearest_points = false;
    // Unsigned requests reach FCL's closed-form capsule–capsule distance (signed ones go to
    // GJK/EPA with a ~1e-6 m tolerance); it returns |core distance| − r1 − r2, negative on
    // overlap (checked in the tests).
    request.enable_signed_distance = false;
  }
};

FclBlockEvaluator::FclBlockEvaluator(const geometry::RobotModel& model)
    : impl_(std::make_unique<Impl>(model)) {}

FclBlockEvaluator::~FclBlockEvaluator() = default;

void FclBlockEvaluator::reserve(const PmuFrame& frame) {
  Impl& im = *impl_;
  if (im.robot_shapes.size() != frame.robots.size()) {
    im.robot_shapes.assign(frame.robots.size(), fcl::Capsuled(0.0, 0.0));
    im.robot_poses.assign(frame.robots.size(), fcl::Transform3d::Identity());
  }
  if (im.human_shapes.size() < frame.humans.size()) {
    im.human_shapes.resize(frame.humans.size(), fcl::Capsuled(0.0, 0.0));
    im.human_poses.resize(frame.humans.size(), fcl::Transform3d::Identity());
  }
}

void FclBlockEvaluator::evaluate(const PmuFrame& frame, const std::vector<int>& links,
                                 std::uint64_t seed, std::uint64_t stream, std::uint64_t t0,
                                 int count, RobotPerturbation robot, BlockWorkspace& ws) {
  Impl& im = *impl_;
  ws.begin(frame, count);
  sampleKeypoints(frame, seed, stream, t0, ws);
  sampleRobot(frame, seed, stream, t0, ws);
  prepareHumans(frame, ws);
  reserve(frame);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < count; ++i) {
    if (robot == RobotPerturbation::kExactFk) {
      for (int j = 0; j < frame.nq; ++j)
        im.q[j] = frame.q[j] + frame.sigma_q[j] * (frame.joints_drawn ? ws.joints[j * B + i] : 0.0);
      geometry::forwardKinematics(*im.model, im.state, im.q);
    }
    for (std::size_t r = 0; r < frame.robots.size(); ++r) {
      const RobotTerm& rt = frame.robots[r];
      if (robot == RobotPerturbation::kExactFk) {
        const auto l = static_cast<std::size_t>(links[static_cast<std::size_t>(rt.link)]);
        const geometry::Capsule& cap =
            im.model->links()[l].bounding_capsules[static_cast<std::size_t>(rt.capsule)];
        const Isometry3& T = im.state.T_world_link[l];
        place(T * cap.a, T * cap.b, rt.radius, im.robot_shapes[r], im.robot_poses[r]);
      } else {
        const SegmentBlock s = ws.robotSegment(static_cast<int>(r));
        place(at(s.ax, s.ay, s.az, i), at(s.bx, s.by, s.bz, i), rt.radius, im.robot_shapes[r],
              im.robot_poses[r]);
      }
    }
    for (std::size_t h = 0; h < frame.humans.size(); ++h) {
      const SegmentBlock s = ws.humanSegment(frame, static_cast<int>(h));
      place(at(s.ax, s.ay, s.az, i), at(s.bx, s.by, s.bz, i), frame.humans[h].radius,
            im.human_shapes[h], im.human_poses[h]);
    }
    for (int l = 0; l < frame.links; ++l) ws.link_min[static_cast<std::size_t>(l) * B + i] = kInf;
    for (const PairTerm& p : frame.pairs) {
      const auto r = static_cast<std::size_t>(p.robot);
      const auto h = static_cast<std::size_t>(p.human);
      fcl::DistanceResultd result;
      const double d = fcl::distance(&im.robot_shapes[r], im.robot_poses[r], &im.human_shapes[h],
                                     im.human_poses[h], im.request, result);
      double& slot = ws.link_min[static_cast<std::size_t>(frame.robots[r].link) * B + i];
      slot = std::min(slot, d);
    }
  }
}

}  // namespace sepmon::monitor::pmu
