#pragma once
// JSON of `sepmon keypoints` records (docs/formats.md, ## sepmon keypoints output): the
// keypoints with their covariances and the per-segment Type B table.
#include <nlohmann/json.hpp>

#include "sepmon/common/types.hpp"
#include "sepmon/geometry/body_model.hpp"
#include "sepmon/perception/conservation_estimator.hpp"
#include "sepmon/perception/keypoints.hpp"

namespace sepmon::app {

nlohmann::json matrixJson(const Mat3& c);
/// The "keypoints" array: per keypoint name, valid, p, cov (Type A), sigma_b and cov_combined
/// (where Type B is known), confidence, source, views.
nlohmann::json keypointsJson(const geometry::Skeleton& skeleton,
                             const perception::HumanObservation& h,
                             const perception::ConservationReport& typeB);
/// The "segments" array: the Type B estimate per bone segment, with this frame's length.
nlohmann::json segmentsJson(const geometry::Skeleton& skeleton,
                            const perception::HumanObservation& h,
                            const perception::ConservationReport& typeB);

}  // namespace sepmon::app
