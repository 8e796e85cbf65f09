#pragma once
// A calibrated depth camera: pinhole intrinsics with optional Brown–Conrady distortion, the
// depth unit, its pose in the world and its depth noise model. Shared by the rig reader, the
// simulator and perception.
#include <string>

#include "sepmon/common/types.hpp"

namespace sepmon::perception {

struct Intrinsics {
  int width = 848;
  int height = 480;
  double fx = 424.0, fy = 424.0;  // px
  double cx = 424.0, cy = 240.0;  // px
  // Brown–Conrady (OpenCV order k1, k2, p1, p2, k3); all zero = no distortion.
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
  bool hasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

/// Stereo depth camera noise (Type A): sigma_z(z) = z^2 * subpixel / (fx * baseline) along the
/// ray, and lateral sigma_px * z / f. Pixels outside [min_range, max_range] are invalid.
struct DepthNoiseModel {
  double subpixel = 0.08;  // px, RMS disparity error (D435 data sheet order of magnitude)
  double baseline = 0.05;  // m
  double sigma_px = 0.3;   // px, lateral pixel noise
  double min_range = 0.2;  // m
  double max_range = 6.0;  // m
  double sigmaZ(double z_m, double fx) const { return z_m * z_m * subpixel / (fx * baseline); }
  double sigmaLateral(double z_m, double f) const { return sigma_px * z_m / f; }
};

struct Camera {
  std::string name;
  Intrinsics intrinsics;
  double depth_scale = 0.001;                        // metres per depth unit of the 16-bit image
  Isometry3 T_world_camera = Isometry3::Identity();  // camera frame: x right, y down, z ahead
  DepthNoiseModel noise;
  bool has_depth = true;  // false: a 2D-only (motion-capture) camera
};

}  // namespace sepmon::perception
