#include <stdexcept>
#include <string>

#include "solver/fabrik_solver.hpp"
#include "solver/solver.hpp"

namespace legik {

const std::vector<std::string_view>& solver_names() {
  static const std::vector<std::string_view> names{"fabrik"};
  return names;
}

std::unique_ptr<Solver> make_solver(std::string_view algorithm, const SolverOptions& options) {
  if (algorithm == "fabrik") return std::make_unique<FabrikSolver>(options);
  std::string known;
  for (std::string_view n : solver_names()) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown IK algorithm '" + std::string(algorithm) +
                              "' (known: " + known + ")");
}

}  // namespace legik
