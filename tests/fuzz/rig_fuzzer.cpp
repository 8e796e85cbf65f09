// rig.yaml (src/io/rig.cpp): any text is a rig or a bad-input error naming the key; an accepted
// rig survives a write/parse round trip.
#include <cstdlib>

#include "fuzz_support.hpp"
#include "sepmon/io/rig.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input = fuzz::text(data, size);
  fuzz::rejectOnlyAsBadInput([&] {
    const io::Rig rig = io::parseRig(input, SEPMON_FUZZ_SOURCE_DIR "/data", "fuzz_rig.yaml");
    // Documented: readRig(writeRig(rig)) gives back an equal rig; the text must parse again.
    const io::Rig back = io::parseRig(io::rigToYaml(rig, SEPMON_FUZZ_SOURCE_DIR "/data"),
                                      SEPMON_FUZZ_SOURCE_DIR "/data", "round_trip.yaml");
    if (back.cameras.size() != rig.cameras.size() || back.fps != rig.fps) std::abort();
  });
  return 0;
}
