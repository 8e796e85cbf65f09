// Nearest-timestamp alignment of camera streams.
#include "sepmon/io/bag_alignment.hpp"

#include <cmath>
#include <stdexcept>

namespace sepmon::io {

std::vector<AlignedFrame> alignCameraTimes(const std::vector<std::vector<double>>& times,
                                           double period_s, double tolerance_s) {
  if (times.empty() || times[0].empty())
    throw std::invalid_argument("alignment: the reference camera has no frames");
  if (!(period_s > 0.0) || !(tolerance_s >= 0.0))
    throw std::invalid_argument("alignment: period must be > 0 and tolerance >= 0");
  // The timeline: the reference's frames, with the periods it missed put back.
  std::vector<double> timeline;
  const std::vector<double>& ref = times[0];
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (i > 0) {
      const double gap = ref[i] - ref[i - 1];
      if (gap > 1.5 * period_s) {
        const long missing = std::lround(gap / period_s) - 1;
        for (long k = 1; k <= missing; ++k)
          timeline.push_back(ref[i - 1] +
                             gap * static_cast<double>(k) / static_cast<double>(missing + 1));
      }
    }
    timeline.push_back(ref[i]);
  }
  std::vector<AlignedFrame> out(timeline.size());
  for (std::size_t k = 0; k < timeline.size(); ++k) {
    out[k].t = timeline[k];
    out[k].source.assign(times.size(), -1);
  }
  for (std::size_t c = 0; c < times.size(); ++c) {
    const std::vector<double>& tc = times[c];
    std::size_t j = 0;
    for (std::size_t k = 0; k < timeline.size(); ++k) {
      const double t = timeline[k];
      while (j + 1 < tc.size() && std::abs(tc[j + 1] - t) <= std::abs(tc[j] - t)) ++j;
      if (tc.empty() || std::abs(tc[j] - t) > tolerance_s) continue;
      // Each frame serves one timeline entry: the nearer one keeps it (ties: the earlier).
      if (k > 0 && out[k - 1].source[c] == static_cast<long>(j)) {
        if (std::abs(tc[j] - t) < std::abs(tc[j] - timeline[k - 1]))
          out[k - 1].source[c] = -1;
        else
          continue;
      }
      out[k].source[c] = static_cast<long>(j);
    }
  }
  return out;
}

std::vector<double> autoClockOffsets(const std::vector<std::vector<double>>& times,
                                     double clock_gap_s) {
  std::vector<double> offsets(times.size(), 0.0);
  if (times.empty() || times[0].empty()) return offsets;
  for (std::size_t c = 1; c < times.size(); ++c)
    if (!times[c].empty() && std::abs(times[c].front() - times[0].front()) > clock_gap_s)
      offsets[c] = times[0].front() - times[c].front();
  return offsets;
}

}  // namespace sepmon::io
