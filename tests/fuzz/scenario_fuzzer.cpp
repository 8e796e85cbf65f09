// Scenario YAML (src/sim/scenario.cpp): any text is a scenario or a bad-input error naming the
// key. Relative paths resolve against data/scenarios, so the bundled URDF can be referenced.
#include "fuzz_support.hpp"
#include "sepmon/sim/scenario.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input = fuzz::text(data, size);
  fuzz::rejectOnlyAsBadInput([&] {
    const sim::Scenario scenario =
        sim::parseScenario(input, SEPMON_FUZZ_SOURCE_DIR "/data/scenarios", "fuzz_scenario.yaml");
    (void)scenario.numFrames();
    (void)scenario.rig();
  });
  return 0;
}
