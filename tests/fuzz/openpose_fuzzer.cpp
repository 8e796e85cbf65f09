// OpenPose JSON (perception/openpose_reader.cpp): any text is parsed or rejected as bad input;
// what is accepted holds only finite numbers and survives a write/parse round trip.
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "sepmon/perception/openpose_reader.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input = fuzz::text(data, size);
  perception::OpenPoseReaderConfig config;  // model from the array length
  fuzz::rejectOnlyAsBadInput([&] {
    const perception::OpenPoseFrame frame =
        perception::parseOpenPoseJson(input, config, "fuzz.json", 7);
    for (const perception::OpenPosePerson& p : frame.people) {
      for (const Vec2& px : p.pixel)
        if (!px.allFinite()) std::abort();
      for (const Vec3& x : p.p3d)
        if (!x.allFinite()) std::abort();
      for (double c : p.confidence)
        if (!std::isfinite(c)) std::abort();
    }
    // Documented: parse(write(f)) reproduces f. A failure here is a finding, not bad input.
    const std::string again = perception::writeOpenPoseJson(frame);
    perception::OpenPoseReaderConfig same;
    same.model = frame.model;
    const perception::OpenPoseFrame back = perception::parseOpenPoseJson(again, same);
    if (back.people.size() != frame.people.size()) std::abort();
  });
  return 0;
}
