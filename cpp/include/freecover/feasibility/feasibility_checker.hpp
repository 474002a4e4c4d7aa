#pragma once
/// Paper Section IV-B, Algorithms 1-2: depth-first search on the discretised J-manifold
/// between neighbouring uv-cells, building the connectivity graph G.

#include <freecover/feasibility/task_constraints.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace freecover {

/// Progress callback: (stage name, fraction done in [0, 1]).
using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;

/// How CONT chooses a new search direction when the current dq fails.
enum class SearchVariant {
  Paper,           ///< Algorithm 2: random first dq; on failure change the least significant joint (by |J column|) first
  PseudoInverse,   ///< dq from the Jacobian pseudo-inverse toward the neighbour's centre, rounded to the grid
  IkWalk,          ///< straight lattice walks (each step one lattice step per joint) to the neighbour's
                   ///< J-cell, to a least-squares step toward its centre, to the IK solution there seeded
                   ///< from the current J-cell; PseudoInverse, after all walks, where they fail
  Continuation,    ///< default: one configuration per cell from an IK seeded by the neighbour it is reached
                   ///< from and pulled toward the start posture; an edge is the straight joint-space line
                   ///< between two cells' configurations, checked at every joint step, so edges compose
                   ///< and any walk on G is a continuous joint path (the guarantee Stage D builds on)
};
const char* to_string(SearchVariant v);
/// Parses "continuation" / "paper" / "pseudo_inverse" / "ik_walk"; throws InvalidInputError otherwise.
SearchVariant search_variant_from_string(const std::string& name);

struct FeasibilityOptions {
  double step = kDefaultJointStep;          ///< delta q, rad
  std::uint64_t seed = 1;                   ///< random dq choice in Algorithm 1
  std::int64_t max_jcells_per_pair = 20000; ///< search budget for one neighbouring pair (J-cells evaluated)
  /// ik_walk only: budget (J-cells) for a pair whose target cell already has a configuration; such a search
  /// can only add an edge to G, not a cell (capped at max_jcells_per_pair).
  std::int64_t max_jcells_per_edge = 2000;
  SearchVariant variant = SearchVariant::Continuation;
  /// Continuation only: the largest move of any joint along one edge, rad (Stage D's joint-jump bound).
  double max_joint_step = 0.35;
  bool eight_neighbours = false;            ///< also link diagonal cells
  /// Continuation only: a feasible-or-not verdict, no full report (placement candidates): stop at the first
  /// cell no rescue reaches and at the first cut-off region (no regrowth from it). A yes is the full
  /// search's yes, with the same result; a no may be one the full search turns into a yes later.
  bool verdict_only = false;
};

/// Why a cell is not connected.
enum class CellStatus {
  Connected,      ///< in the start cell's component
  Start,          ///< the start cell
  Unreached,      ///< not searched (the start failed or the run was cancelled)
  NoIk,           ///< no configuration meets the constraints there: out of reach
  Exhausted,      ///< reachable by IK, but every J-space search toward it ran out of valid transitions
  BudgetReached,  ///< reachable by IK, but a search toward it stopped at max_jcells_per_pair
};
const char* to_string(CellStatus s);

/// A 4-connected group of cells outside the start component sharing one status.
struct UnreachableRegion {
  CellStatus status = CellStatus::NoIk;
  ConstraintViolation cause = ConstraintViolation::None;  ///< the violation met most often there
  std::vector<int> cells;
  Eigen::Vector2d uv_min = Eigen::Vector2d::Zero();  ///< bounding box of the cells, m
  Eigen::Vector2d uv_max = Eigen::Vector2d::Zero();  ///< m
  std::string reason;                                ///< e.g. "12 cells (no IK): u 0.30-0.42 m, ..."
  /// "no_configuration_within_alpha" (no IK from any seed tried), "not_connected" (reachable, but no
  /// continuous motion from the start's component) or "collision".
  std::string kind;
  /// What shows it, for report.json: numbers (seeds tried, best residuals in mm and deg, cell indices
  /// of the blocking pair) and `blocking`, the joint or constraint that blocks, in words.
  std::map<std::string, double> evidence;
  std::string blocking;
};

struct FeasibilityResult {
  bool feasible = false;
  std::string reason;                        ///< empty when feasible
  /// G: pairs (a, b) of neighbouring cell indices with neighbouring feasibility continuity; the search
  /// went from a's configuration to b.
  std::vector<std::pair<int, int>> edges;
  std::vector<int> component;                ///< per cell: component id, 0 = the start cell's, -1 = unreached
  int num_components = 0;                    ///< components among the cells that have a configuration
  std::vector<Eigen::VectorXd> cell_q;       ///< per cell: a configuration reached there (empty if none), rad
  std::vector<CellStatus> status;            ///< per cell
  std::vector<ConstraintViolation> cause;    ///< per cell outside component 0: the violation met most often
  std::vector<UnreachableRegion> regions;    ///< cells outside component 0, grouped (largest first)
  int start_cell = -1;
  double offset_tolerance = 0.0;             ///< m, the band used for eq. 13
  std::int64_t pairs_checked = 0;
  std::int64_t jcells_visited = 0;           ///< J-cells evaluated (FK + ray cast) by all pair searches
  std::int64_t pairs_exhausted = 0;          ///< searches that ran out of valid transitions
  std::int64_t pairs_budget_reached = 0;     ///< searches stopped by their budget
  std::vector<std::int32_t> pair_jcells;     ///< per pair checked, in order: J-cells evaluated
  std::vector<float> pair_us;                ///< per pair checked, in order: wall time of the check, us
  /// The J-cell chain behind each edge (same order as edges): consecutive configurations one step apart.
  std::vector<std::vector<Eigen::VectorXd>> edge_chains;
};

/// Outcome of one neighbouring-pair search (Algorithm 2, CONT).
struct PairCheck {
  CellStatus status = CellStatus::Exhausted;  ///< Connected, Exhausted or BudgetReached
  Eigen::VectorXd q;                          ///< configuration reached over to_cell (Connected only), rad
  std::int64_t jcells_visited = 0;            ///< J-cells evaluated
  std::vector<Eigen::VectorXd> chain;         ///< q_from ... q, one step apart (keep_chain only)
};

/// Runs Algorithm 1 from the start configuration q_start (IK-seeded onto the surface first).
/// Thread-safe: run() keeps all its state local.
class FeasibilityChecker {
 public:
  /// Throws InvalidInputError for a bad option (non-positive step or budgets) or when the evaluator's offset
  /// band was derived from another joint step than options.step.
  FeasibilityChecker(const TaskConstraintEvaluator& constraints, const RobotModel& robot,
                     const FeasibilityOptions& options);
  /// Searches from start_cell (or, if -1, the first of the 16 cells nearest to the point the tool aims at,
  /// TCP + d * a, in q_start, where the IK from q_start succeeds). `keep_chains` fills edge_chains. `progress` gets the fraction of cells
  /// reached; a set `cancel` stops the search (reason "cancelled"). Throws InvalidInputError for a q_start
  /// of the wrong size or a start_cell outside the grid.
  FeasibilityResult run(const Eigen::VectorXd& q_start, int start_cell = -1, bool keep_chains = false,
                        const ProgressCallback& progress = {}, const std::atomic<bool>* cancel = nullptr) const;
  /// Algorithm 2 alone: from q_from (meeting the constraints over from_cell) to a configuration over the
  /// neighbouring to_cell, on the J-cell lattice through q_from. Throws InvalidInputError when q_from
  /// fails the constraints or lies over another cell, or the cells are not neighbours.
  PairCheck check_pair(const Eigen::VectorXd& q_from, int from_cell, int to_cell, bool keep_chain = false) const;

 private:
  const TaskConstraintEvaluator& constraints_;
  const RobotModel& robot_;
  FeasibilityOptions options_;
};

}  // namespace freecover
