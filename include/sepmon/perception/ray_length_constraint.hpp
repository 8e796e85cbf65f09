#pragma once
// A keypoint seen by one camera lies on that camera's ray through its 2D detection; the depth
// image says how far along. Unless something in front of the joint returned the depth: often
// its own limb (a forearm pointing at the camera hides the elbow behind the hand). Known
// distances to well-measured neighbours (bone lengths from the Type B estimator) decide: the
// measured depth agrees with them, or the joint lies where the ray meets their spheres behind
// the visible surface, or no place on the ray agrees with the evidence (docs/keypoints.md,
// "Single-view keypoints and bone lengths").
#include <vector>

#include "sepmon/common/types.hpp"

namespace sepmon::perception {

/// A known distance between keypoints a and b (a bone or a rigid pair), e.g. the Type B
/// estimator's window mean, with the spread of the measured lengths.
struct KnownLength {
  int a = -1, b = -1;
  double length_m = 0.0;
  double sigma_m = 0.0;
};

/// A well-measured neighbour: its position and the distance the keypoint keeps from it, with
/// the standard deviation of that distance residual (length spread and neighbour position).
struct RayAnchor {
  Vec3 p_world = Vec3::Zero();
  double length_m = 0.0;
  double sigma_m = 0.0;
};

struct RayConstraintConfig {
  double gate_k = 3.0;       // consistency gates, in standard deviations
  double max_sigma_m = 0.1;  // a constrained depth less certain than this is no estimate
};

/// A position along a ray: t (m from the origin) and its standard deviation.
struct RayDepth {
  double t = 0.0;
  double sigma = 0.0;
};

enum class RayConstraintResult {
  kNoAnchor,    // nothing to check against: the measured depth stands
  kConsistent,  // the measured depth agrees with every anchor; both place the joint
  kMoved,       // the measured depth does not; the anchors alone place the joint
  kRejected,    // no place on the ray, behind the visible surface, agrees with the anchors
};
const char* toString(RayConstraintResult result);

/// `origin` + t·`dir` (dir unit) is the keypoint's ray, `measured` its lifted depth, `t_min`
/// the nearest the joint can be (the visible surface less its noise: whatever returned the
/// depth lies in front of or at the joint). The measured depth is consistent when every
/// anchor's residual |p(t) − a| − L is within gate_k of its standard deviation (the anchor's
/// σ and the measured depth's, through dr/dt); then `out` is the weighted least-squares t of
/// the measured depth and the anchors together. Otherwise the weighted least-squares t ≥ t_min
/// over the anchors, with σ_t² = 1 / Σ (dr_i/dt)² / σ_i²; where two separate solutions fit
/// (the ray crosses a sphere twice behind the surface), their midpoint with σ_t covering both.
/// kRejected when no t fits within the gates or σ_t > max_sigma_m. `out` is set for
/// kConsistent and kMoved.
RayConstraintResult constrainOnRay(const Vec3& origin, const Vec3& dir, RayDepth measured,
                                   double t_min, const std::vector<RayAnchor>& anchors,
                                   const RayConstraintConfig& config, RayDepth* out);

}  // namespace sepmon::perception
