// robot/joint_states.csv (src/io/joint_states.cpp): any bytes are joint states or a bad-input
// error naming the file, line and column; accepted states have finite, strictly increasing
// times (joint values may be nan/inf as recorded: the monitor reports them per frame), and
// interpolate inside their time range to finite values where every sample is finite.
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "sepmon/io/joint_states.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::scratchFile(data, size, ".csv");
  fuzz::rejectOnlyAsBadInput([&] {
    const io::JointStates states = io::JointStates::readCsv(path);
    bool all_finite = true;
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (!std::isfinite(states.time(i))) std::abort();
      if (i > 0 && !(states.time(i) > states.time(i - 1))) std::abort();
      all_finite = all_finite && states.sample(i).allFinite();
    }
    if (!states.empty()) {
      const double mid = 0.5 * states.time(0) + 0.5 * states.time(states.size() - 1);
      VecX q(states.numJoints());
      states.at(mid, q);
      if (all_finite && std::isfinite(mid) && !q.allFinite()) std::abort();
      if (states.sampleGap(mid) < 0.0) std::abort();
    }
  });
  return 0;
}
