#pragma once
// Private to the feasibility area: the Continuation variant of Stage B (SearchVariant::Continuation).

#include "freecover/feasibility/feasibility_checker.hpp"

#include <atomic>

namespace freecover::detail {

/// Stage B with one configuration per cell, reached by continuation from a neighbour and linked to its
/// neighbours by straight joint-space lines checked at every joint step. Thread-safe (all state local).
FeasibilityResult run_continuation(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
                                   const Eigen::VectorXd& q_start, int start_cell, bool keep_chains,
                                   const ProgressCallback& progress, const std::atomic<bool>* cancel);

/// With start_cell = -1, the `count` cells nearest to the point the tool aims at in q_start (TCP + d * a),
/// nearest first; else start_cell alone.
std::vector<int> start_candidates(const TaskConstraintEvaluator& constraints, const Eigen::VectorXd& q_start,
                                  int start_cell, int count);

/// q with every joint within `band` (rad) of a position limit moved `shift` (rad) away from it, never
/// further than `band` from that limit nor past the middle of the joint's range.
Eigen::VectorXd backed_off(const Eigen::VectorXd& q, const JointLimits& limits, double band, double shift);

/// For each cell, the nearest cell (in 4-neighbour grid steps) for which `reached` is true, or -1.
std::vector<int> nearest_reached(const UvGrid& grid, const std::vector<bool>& reached);

/// "0.42": metres with two decimals, for messages.
std::string format_m(double value);

/// An infeasible result's reason: its component count, then the first three regions' reasons.
std::string regions_summary(const FeasibilityResult& r);

/// " (j 3, k 4) at (0.52, -0.10, 0.31) m": a cell named by its grid indices and its world position.
std::string name_cell(const UvGrid& grid, int cell);

}  // namespace freecover::detail
