#pragma once
// `sepmon keypoints` without OpenPose input: the person's keypoints from the skeleton fitter on
// the fused cloud, run by the monitor itself (the same cloud, background, clusters and fitter
// as `sepmon monitor` and `sepmon replay`).
#include <string>

#include "sepmon/io/recording.hpp"
#include "sepmon/monitor/monitor_config.hpp"

namespace sepmon::app {

/// Writes one sepmon.keypoints/1 record per frame of `dir` (a PCD sequence when it has
/// clouds/, else `rec`'s depth images) to `out` (stdout when empty), at most `frames` frames
/// (0: all). Throws sepmon::InputError when the recording has neither depth images nor clouds,
/// or after the run when a frame's input was unusable.
int runFittedKeypoints(const std::string& dir, const io::Recording& rec,
                       monitor::MonitorConfig config, const std::string& out, long frames);

}  // namespace sepmon::app
