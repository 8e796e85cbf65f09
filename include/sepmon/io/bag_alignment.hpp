#pragma once
// Time alignment of several cameras' frame times onto one timeline (docs/formats.md,
// ## RealSense bag input): the reference camera (rig camera 0) sets the timeline, gaps in it
// longer than 1.5 periods are filled with the missing periods, and every camera contributes
// its nearest frame within the tolerance, each frame at most once; anything else is a dropout.
#include <vector>

namespace sepmon::io {

struct AlignedFrame {
  double t = 0.0;            // s, timeline time (the reference camera's clock)
  std::vector<long> source;  // per camera: index into its times, -1 = dropout
};

/// `times[c]`: camera c's frame times (s, already on the common clock, non-decreasing);
/// `period_s` > 0; `tolerance_s` >= 0. Throws std::invalid_argument otherwise or when the
/// reference camera has no frames.
std::vector<AlignedFrame> alignCameraTimes(const std::vector<std::vector<double>>& times,
                                           double period_s, double tolerance_s);

/// Clock offsets (s, added to each camera's times) when none are given: 0 for the reference;
/// a camera whose first frame is more than `clock_gap_s` from the reference's first frame runs
/// on another clock, and its first frame is moved onto the reference's first frame.
std::vector<double> autoClockOffsets(const std::vector<std::vector<double>>& times,
                                     double clock_gap_s = 1.0);

}  // namespace sepmon::io
