#include "sepmon/monitor/camera_placement.hpp"

#include <sstream>

#include "sepmon/common/error.hpp"
#include "sepmon/geometry/bounding_capsules.hpp"

namespace sepmon::monitor {
namespace {

// Links whose pose does not depend on q: the root and links attached to it by fixed joints.
std::vector<bool> staticLinks(const geometry::RobotModel& model) {
  std::vector<bool> fixed(model.links().size(), false);
  for (int l : model.linkOrder()) {
    const int j = model.links()[l].parent_joint;
    if (j < 0) {
      fixed[l] = true;
    } else {
      const geometry::Joint& joint = model.joints()[j];
      fixed[l] = !joint.movable() && fixed[joint.parent_link];
    }
  }
  return fixed;
}

}  // namespace

void checkCameraPlacement(const io::Rig& rig, const geometry::RobotModel& model,
                          const std::string& rig_file) {
  geometry::RobotState state(model);
  forwardKinematics(model, state, VecX::Zero(model.nq()));  // static links: any q will do
  const std::vector<bool> fixed = staticLinks(model);
  const Vec3 base = rig.robot.T_world_base.translation();
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    const perception::Camera& cam = rig.cameras[c];
    const std::string key = "cameras[" + std::to_string(c) + "].T_world_camera";
    const auto fail = [&](const std::string& why) {
      throw InputError("camera '" + cam.name + "' " + why, rig_file, -1, key);
    };
    const Vec3 centre = cam.T_world_camera.translation();
    for (std::size_t l = 0; l < model.links().size(); ++l) {
      if (!fixed[l]) continue;
      for (const geometry::Capsule& local : model.links()[l].bounding_capsules) {
        const geometry::Capsule world = geometry::transform(state.T_world_link[l], local);
        if (geometry::capsuleSignedDistance(world, centre) <= 0.0)
          fail("is inside the robot's link '" + model.links()[l].name + "'");
      }
    }
    const Vec3 p = cam.T_world_camera.inverse() * base;  // base origin in the camera frame
    std::ostringstream where;
    where << "(base origin at x " << p.x() << ", y " << p.y() << ", z " << p.z()
          << " m in the camera frame)";
    if (!(p.z() > 0.0))
      fail("looks away from the robot: the robot base is behind it " + where.str());
    const auto& in = cam.intrinsics;
    const double u = in.fx * p.x() / p.z() + in.cx;
    const double v = in.fy * p.y() / p.z() + in.cy;
    const double mu = kImageMargin * in.width, mv = kImageMargin * in.height;
    if (u < -mu || u > in.width + mu || v < -mv || v > in.height + mv) {
      std::ostringstream os;
      os << "does not see the robot base: it projects to pixel (" << u << ", " << v
         << ") outside the " << in.width << "x" << in.height << " image " << where.str();
      fail(os.str());
    }
    if (cam.has_depth && p.z() > cam.noise.max_range) {
      std::ostringstream os;
      os << "has the robot base beyond its depth range (z " << p.z() << " m > max_range "
         << cam.noise.max_range << " m)";
      fail(os.str());
    }
  }
}

}  // namespace sepmon::monitor
