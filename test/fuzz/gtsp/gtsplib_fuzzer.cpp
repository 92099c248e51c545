// libFuzzer entry for the GTSP-LIB reader: any bytes must give kOk or kParseError with a reason,
// never a crash, a hang or unbounded memory. Small instances that parse are also built and solved
// briefly, and the tour must be feasible.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/exec/budget.hpp"
#include "core/gtsp/gtsplib.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/solver.hpp"

namespace {
constexpr std::int32_t kSolveUpTo = 64;
gatsbi::gtsp::Capacity capacity() {
  gatsbi::gtsp::Capacity c;
  c.max_vertices = kSolveUpTo;
  c.max_clusters = kSolveUpTo;
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gatsbi::gtsp;
  static Instance instance(capacity());
  static Solver solver(SolverConfig{capacity(), 1, 10});
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  GtspLibProblem problem;
  ParseError error;
  const Status s = parseGtspLib(text, problem, &error);
  if (s != Status::kOk) {
    if (s != Status::kParseError || error.reason == nullptr || error.reason[0] == '\0') std::abort();
    return 0;
  }
  if (problem.dimension > kSolveUpTo) return 0;
  if (buildInstance(problem, instance) != Status::kOk) return 0;
  if (solver.load(instance) != Status::kOk) return 0;
  gatsbi::exec::Budget budget = gatsbi::exec::Budget::work(5000);
  const SolveResult r = solver.solve(budget);
  if (instance.checkTour(r.tour) != Status::kOk) std::abort();
  return 0;
}
