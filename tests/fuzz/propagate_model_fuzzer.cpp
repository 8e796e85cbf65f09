// `sepmon propagate` model files (apps/cmd_propagate.cpp's reader, then the expression model,
// the Monte Carlo run and the law of propagation): the subcommand runs on the input with a few
// trials on one thread. Bad input must be an InputError (exit code 2), never a crash.
#include <CLI/CLI.hpp>
#include <functional>

#include "command.hpp"
#include "fuzz_support.hpp"

namespace sepmon::app {
std::vector<Command>& commandRegistry() {
  static std::vector<Command> registry;
  return registry;
}
}  // namespace sepmon::app

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::scratchFile(data, size, ".yaml");
  for (const app::Command& command : app::commandRegistry()) {
    if (command.name != "propagate") continue;
    CLI::App cli;
    const std::function<int()> action = command.setup(cli);
    cli.parse(path + " --trials 50 --threads 1 --json", false);
    fuzz::rejectOnlyAsBadInput([&] { action(); });
  }
  return 0;
}
