#pragma once
// Checks made before the first frame that every camera of the rig can watch the robot: a camera
// that looks away from the cell, or one placed inside the robot's base, would deliver frames
// that parse and still carry no evidence about the person near the robot (docs/safety.md,
// "Configuration checked before the first frame").
#include <string>

#include "sepmon/geometry/robot_model.hpp"
#include "sepmon/io/rig.hpp"

namespace sepmon::monitor {

/// Throws sepmon::InputError naming `rig_file` and 'cameras[i].T_world_camera' (or
/// 'robot.T_world_base') when, for a camera i of the rig:
///  - its optical centre lies inside the bounding capsules of a robot link that does not move
///    (the root link and the links fixed to it), or
///  - the robot base origin (T_world_base) is behind the camera or outside its image (pinhole,
///    `kImageMargin` of the image size beyond the border tolerated for lens distortion), or
///  - for a depth camera, the base origin lies beyond the noise model's max_range (no depth).
void checkCameraPlacement(const io::Rig& rig, const geometry::RobotModel& model,
                          const std::string& rig_file);

/// Fraction of the image width/height beyond the border that still counts as "in the image".
constexpr double kImageMargin = 0.05;

}  // namespace sepmon::monitor
