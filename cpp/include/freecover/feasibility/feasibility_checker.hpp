#pragma once
/// Paper Section IV-B, Algorithms 1-2: depth-first search on the discretised J-manifold
/// between neighbouring uv-cells, building the connectivity graph G.

#include <freecover/feasibility/task_constraints.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace freecover {

/// Progress callback: (stage name, fraction done in [0, 1]).
using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;

/// How CONT chooses a new search direction when the current dq fails.
enum class SearchVariant {
  Paper,           ///< Algorithm 2: change the least significant joint (by |J column|) first
  PseudoInverse,   ///< dq from the Jacobian pseudo-inverse toward the neighbour's centre, rounded to the grid
};

struct FeasibilityOptions {
  double step = 0.5 * 3.14159265358979323846 / 180.0;  ///< delta q, rad
  std::uint64_t seed = 1;                   ///< random dq choice in Algorithm 1
  std::int64_t max_jcells_per_pair = 20000; ///< search budget for one neighbouring pair
  SearchVariant variant = SearchVariant::Paper;
  bool eight_neighbours = false;            ///< also link diagonal cells
};

/// Why a cell is not connected.
enum class CellStatus { Connected, Start, Unreached, NoIk, Exhausted, BudgetReached };
const char* to_string(CellStatus s);

struct FeasibilityResult {
  bool feasible = false;
  std::string reason;                        ///< empty when feasible
  std::vector<std::pair<int, int>> edges;    ///< G: pairs of cell indices with neighbouring feasibility continuity
  std::vector<int> component;                ///< per cell: component id, 0 = the start cell's, -1 = unreached
  int num_components = 0;
  std::vector<Eigen::VectorXd> cell_q;       ///< per cell: a configuration reached there (empty if none)
  std::vector<CellStatus> status;            ///< per cell
  int start_cell = -1;
  std::int64_t pairs_checked = 0;
  std::int64_t jcells_visited = 0;
  std::int64_t pairs_exhausted = 0;          ///< searches that ran out of valid transitions
  std::int64_t pairs_budget_reached = 0;     ///< searches stopped by max_jcells_per_pair
  /// The J-cell chain behind each edge (same order as edges): consecutive configurations one step apart.
  std::vector<std::vector<Eigen::VectorXd>> edge_chains;
};

/// Runs Algorithm 1 from the start configuration q_start (IK-seeded onto the surface first).
class FeasibilityChecker {
 public:
  FeasibilityChecker(const TaskConstraintEvaluator& constraints, const RobotModel& robot,
                     const FeasibilityOptions& options);
  /// Searches from start_cell (or, if -1, the cell nearest the TCP of q_start). `keep_chains` fills edge_chains.
  FeasibilityResult run(const Eigen::VectorXd& q_start, int start_cell = -1, bool keep_chains = false,
                        const ProgressCallback& progress = {}, const std::atomic<bool>* cancel = nullptr) const;

 private:
  const TaskConstraintEvaluator& constraints_;
  const RobotModel& robot_;
  FeasibilityOptions options_;
};

}  // namespace freecover
