#pragma once
// What users of an anytime tour solver need, whichever cluster model it solves: the partition
// GTSP (Solver) or the covering variant (CoverSolver). The lazy edge evaluation and the mission
// planner work through this.
#include <span>

#include "core/exec/budget.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/types.hpp"

namespace gatsbi::gtsp {

struct SolveResult;

class TourSolver {
 public:
  virtual ~TourSolver() = default;
  virtual Status load(const Instance& instance) = 0;
  virtual Status warmStart(std::span<const VertexId> tour) = 0;
  // Starts from a partial order instead of a construction: the start vertex, then `order` (vertices
  // already placed or out of range are skipped), then repaired to a feasible tour. kWrongModel
  // where the model has no such repair (the partition model).
  virtual Status warmStartPartial(std::span<const VertexId> order) = 0;
  virtual Status updateCost(VertexId from, VertexId to, Cost cost) = 0;
  virtual void reseed(std::uint64_t seed) = 0;
  virtual SolveResult solve(exec::Budget& budget) = 0;
  virtual bool hasTour() const = 0;
  virtual Cost bestCost() const = 0;
  virtual std::span<const VertexId> bestTour() const = 0;
};

}  // namespace gatsbi::gtsp
