// Expression models of `sepmon propagate` (src/uncertainty/expression_model.cpp, muParser):
// line 1 names the inputs (comma-separated), every further line is one output expression. Any
// text is a model or a bad-input error; an accepted model evaluates without crashing.
#include <sstream>
#include <vector>

#include "fuzz_support.hpp"
#include "sepmon/uncertainty/expression_model.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream lines(fuzz::text(data, size));
  std::string line;
  std::vector<std::string> inputs;
  if (std::getline(lines, line)) {
    std::istringstream names(line);
    for (std::string name; std::getline(names, name, ',');) inputs.push_back(name);
  }
  std::vector<uncertainty::ExpressionModel::Output> outputs;
  while (std::getline(lines, line) && outputs.size() < 8)
    outputs.push_back({"Y" + std::to_string(outputs.size() + 1), line});
  fuzz::rejectOnlyAsBadInput([&] {
    const uncertainty::ExpressionModel model(inputs, outputs);
    const auto evaluator = model.makeEvaluator();
    std::vector<double> x(model.inputCount(), 0.5), y(model.outputCount());
    evaluator->evaluate(x.data(), y.data());
    uncertainty::MatX X = uncertainty::MatX::Constant(3, static_cast<Eigen::Index>(x.size()), -2.0);
    uncertainty::MatX Y(3, static_cast<Eigen::Index>(y.size()));
    evaluator->evaluateBlock(X, Y);
  });
  return 0;
}
