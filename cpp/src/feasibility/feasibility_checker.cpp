#include "freecover/feasibility/feasibility_checker.hpp"

#include "feasibility/continuation.hpp"
#include "feasibility/jcell_search.hpp"
#include "freecover/error.hpp"
#include "freecover/robot/ik.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <unordered_set>

namespace freecover {

using detail::Lattice;
using detail::PairEnd;
using detail::PairOutcome;
using detail::format_m;
using detail::regions_summary;

SearchVariant search_variant_from_string(const std::string& name) {
  if (name == "paper") return SearchVariant::Paper;
  if (name == "pseudo_inverse") return SearchVariant::PseudoInverse;
  if (name == "ik_walk") return SearchVariant::IkWalk;
  if (name == "continuation") return SearchVariant::Continuation;
  throw InvalidInputError("feasibility variant must be 'continuation', 'ik_walk', 'paper' or 'pseudo_inverse', got '" +
                          name + "'");
}

const char* to_string(SearchVariant v) {
  switch (v) {
    case SearchVariant::Paper: return "paper";
    case SearchVariant::PseudoInverse: return "pseudo_inverse";
    case SearchVariant::IkWalk: return "ik_walk";
    case SearchVariant::Continuation: return "continuation";
  }
  return "unknown";
}

const char* to_string(CellStatus s) {
  switch (s) {
    case CellStatus::Connected: return "connected";
    case CellStatus::Start: return "start";
    case CellStatus::Unreached: return "unreached";
    case CellStatus::NoIk: return "no_ik";
    case CellStatus::Exhausted: return "exhausted";
    case CellStatus::BudgetReached: return "budget_reached";
  }
  return "unknown";
}

namespace {

constexpr int kProgressEveryPairs = 64;
// With start_cell = -1, how many cells nearest to the aimed point are tried before giving up: the
// nearest one may need a pose the IK cannot reach from q_start (e.g. a wrist at its limit).
constexpr int kStartCandidates = 16;

using ViolationCounts = std::array<std::int64_t, detail::kNumViolations>;

ConstraintViolation most_frequent(const ViolationCounts& counts) {
  int best = 0;  // None unless some violation was seen
  for (int v = 1; v < detail::kNumViolations; ++v)
    if (counts[v] > counts[best]) best = v;
  return static_cast<ConstraintViolation>(best);
}

std::string explain(CellStatus status, ConstraintViolation cause) {
  switch (status) {
    case CellStatus::NoIk:
      if (cause == ConstraintViolation::Angle) return "the arm reaches it only with the tool tilted beyond max_angle";
      if (cause == ConstraintViolation::JointLimits) return "the joint limits forbid the pose there";
      return "the part is out of the arm's reach there";
    case CellStatus::Exhausted:
      return std::string("cut off: the joint-space search found no path there (most rejected J-cells: ") +
             to_string(cause) + ")";
    case CellStatus::BudgetReached:
      return "the search budget ran out there (raise feasibility.max_jcells_per_pair)";
    case CellStatus::Unreached: return "not searched";
    case CellStatus::Connected:
    case CellStatus::Start: break;
  }
  return "";
}

/// One run of Algorithm 1 with its bookkeeping; all state is local to the run.
class FeasibilityRun {
 public:
  FeasibilityRun(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
                 const Eigen::VectorXd& q_start, bool keep_chains, const ProgressCallback& progress,
                 const std::atomic<bool>* cancel)
      : constraints_(constraints), grid_(constraints.grid()), options_(options), q_start_(q_start),
        progress_(progress), cancel_(cancel), search_(constraints, options, q_start, keep_chains),
        keep_chains_(keep_chains), lattice_(grid_.size()), cell_ik_ok_(grid_.size(), false), ik_q_(grid_.size()),
        budget_hit_(grid_.size(), false), counts_(grid_.size(), ViolationCounts{}) {
    FeasibilityResult& r = result_;
    r.component.assign(grid_.size(), -1);
    r.cell_q.assign(grid_.size(), Eigen::VectorXd());
    r.status.assign(grid_.size(), CellStatus::Unreached);
    r.cause.assign(grid_.size(), ConstraintViolation::None);
    r.offset_tolerance = constraints.offset_tolerance();
  }

  FeasibilityResult run(int start_cell) {
    FeasibilityResult& r = result_;
    std::optional<Lattice> start;
    std::string first_failure;  // the nearest candidate's, the one reported
    const std::vector<int> candidates = detail::start_candidates(constraints_, q_start_, start_cell, kStartCandidates);
    for (int candidate : candidates) {
      start = start_jcell(candidate);
      if (start || first_failure.empty()) r.start_cell = candidate;
      if (start) break;
      if (first_failure.empty()) first_failure = start_failure_;
    }
    start_failure_ = start ? "" : first_failure;
    if (!start && candidates.size() > 1)
      start_failure_ += "the " + std::to_string(candidates.size() - 1) + " next nearest cells fail too; ";
    if (start) {
      r.status[r.start_cell] = CellStatus::Start;
      grow_component(r.start_cell, *start, 0);
      if (cancelled()) {
        finish_cancelled();
        return std::move(r);
      }
    }
    classify_unconnected();
    if (start) grow_cut_off_components();
    build_regions(start.has_value());
    count_components();
    r.feasible = start && r.regions.empty() && r.num_components == 1;
    if (!r.feasible) r.reason = start_failure_ + regions_summary(r);
    fill_configurations();
    if (progress_) progress_("feasibility", 1.0);
    return std::move(r);
  }

 private:
  /// IK at the cell centre: the TCP at offset d along the normal, a = -b. `follow_seed`: the target
  /// orientation is the seed's TCP orientation turned by the least rotation that brings its z onto -b,
  /// and the full pose is solved (a one-parameter redundancy: the answer stays next to the seed, which
  /// the lattice walk between neighbours needs); otherwise the roll about a is free (the start cell).
  /// Returns the configuration when it meets the constraints and maps into the cell.
  std::optional<Eigen::VectorXd> cell_ik(int cell, const Eigen::VectorXd& seed, ConstraintViolation& why,
                                         std::string* ik_reason = nullptr, bool follow_seed = false) const {
    const UvCell& c = grid_.cell(cell);
    const Eigen::Isometry3d seed_tcp = constraints_.robot().fk(seed) * constraints_.tool();
    const Eigen::Vector3d z = -c.normal;
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.linear() = Eigen::Quaterniond::FromTwoVectors(seed_tcp.linear().col(2), z).toRotationMatrix() *
                      seed_tcp.linear();
    target.translation() = c.point + constraints_.task().offset * c.normal;

    IkResult best = solve_cell_ik(target, seed, follow_seed ? IkMode::Full : IkMode::FreeToolZ);
    // Away from the seed (the start cell, a cell cut off from the others) a local IK can stall at a
    // joint limit: try again from the seed turned toward the target about the base axis (joint 1).
    if (!best.success && !follow_seed && seed.size() > 0) {
      Eigen::VectorXd turned = seed;
      turned[0] = std::atan2(target.translation().y(), target.translation().x());
      const JointLimits& limits = constraints_.robot().limits();
      turned[0] = std::clamp(turned[0], limits.lower[0], limits.upper[0]);
      const IkResult retry = solve_cell_ik(target, turned, IkMode::FreeToolZ);
      if (retry.success) best = retry;
    }
    if (ik_reason) *ik_reason = best.reason;
    const ConstraintCheck check = constraints_.check(best.q);
    if (check.ok() && check.cell == cell) return best.q;
    why = check.ok() ? ConstraintViolation::Offset : check.violation;  // ok elsewhere: the IK fell short
    return std::nullopt;
  }

  /// solve_ik in `mode`, then with the tool z within half of alpha (near the edge of reach a tilted
  /// tool may still make it; the half leaves eq. 14 a margin).
  IkResult solve_cell_ik(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed, IkMode mode) const {
    IkOptions ik;
    ik.tool = constraints_.tool();
    ik.mode = mode;
    IkResult result = solve_ik(constraints_.robot(), target, seed, ik);
    if (result.success) return result;
    ik.mode = IkMode::ToolZCone;
    ik.cone_angle = 0.5 * constraints_.task().max_angle;
    return solve_ik(constraints_.robot(), target, seed, ik);
  }

  std::optional<Lattice> start_jcell(int cell) {
    ConstraintViolation why = ConstraintViolation::None;
    std::string ik_reason;
    const std::optional<Eigen::VectorXd> q = cell_ik(cell, q_start_, why, &ik_reason);
    const UvCell& c = grid_.cell(cell);
    std::ostringstream where;
    where << "start cell " << cell << " (j " << c.j << ", k " << c.k << ", centre (" << format_m(c.point.x()) << ", "
          << format_m(c.point.y()) << ", " << format_m(c.point.z()) << ") m)";
    if (!q) {
      start_failure_ = "no IK at the " + where.str() + ": " + (ik_reason.empty() ? to_string(why) : ik_reason) + "; ";
      return std::nullopt;
    }
    std::optional<Lattice> x = search_.snap(*q, cell);
    if (!x)
      start_failure_ = "the IK solution at the " + where.str() +
                       " has no J-cell within one step that meets the constraints (offset tolerance " +
                       format_m(1000 * constraints_.offset_tolerance()) +
                       " mm): raise task.offset_tolerance or lower feasibility.step; ";
    return x;
  }

  bool cancelled() const { return cancel_ != nullptr && cancel_->load(); }

  void mark_reached(int cell, const Lattice& x, int component) {
    lattice_[cell] = x;
    result_.component[cell] = component;
    ++reached_;
    if (component == 0 && result_.status[cell] != CellStatus::Start) result_.status[cell] = CellStatus::Connected;
  }

  using Clock = std::chrono::steady_clock;

  /// A reached cell whose neighbours are being checked.
  struct Expansion {
    int cell;
    std::vector<int> neighbours;
    std::size_t next = 0;
  };

  /// A pair whose straight walks failed, waiting for its depth-first search.
  struct Deferred {
    int cell;
    int neighbour;
    PairOutcome outcome;   // the walks' J-cells and rejections
    Clock::duration took;  // and the time
  };

  /// Algorithm 1's TREESEARCH with an explicit stack. Deviation from the paper: every neighbour of an
  /// expanded cell is checked, also one already visited (that adds only an edge; the search descends
  /// into unvisited ones only). The paper's "unvisited neighbours" yields a spanning tree, which a
  /// raster pattern (consecutive waypoints are neighbouring cells) cannot follow.
  /// The IkWalk variant links by straight walks first and runs the depth-first search of a pair whose
  /// walks failed only once no walk is left to try: a failing search spends its whole budget, and its
  /// target is mostly reached by a walk from another neighbour meanwhile (the search then can only add
  /// an edge, and gets the smaller edge budget).
  void grow_component(int root, const Lattice& root_x, int component) {
    mark_reached(root, root_x, component);
    std::vector<Expansion> stack{{root, grid_.neighbours(root, options_.eight_neighbours)}};
    std::vector<Deferred> deferred;
    for (std::size_t next = 0;; ++next) {
      expand(stack, deferred, component);
      if (cancelled() || next == deferred.size()) return;
      search_deferred(deferred[next], stack, component);
    }
  }

  /// Checks the neighbours of the cells on the stack (and of the cells that reaches) until it is empty.
  void expand(std::vector<Expansion>& stack, std::vector<Deferred>& deferred, int component) {
    while (!stack.empty()) {
      if (cancelled()) return;
      Expansion& top = stack.back();
      if (top.next == top.neighbours.size()) {
        stack.pop_back();
        continue;
      }
      const int cell = top.cell;
      const int neighbour = top.neighbours[top.next++];
      // A failed pair is tried again from the other side, which starts from another configuration.
      if (linked(cell, neighbour)) continue;
      const Clock::time_point t0 = Clock::now();
      if (options_.variant != SearchVariant::IkWalk) {
        PairOutcome searched = search(cell, neighbour);  // before the clock is read: argument order is unspecified
        finish(cell, neighbour, std::move(searched), Clock::now() - t0, stack, component);
        continue;
      }
      PairOutcome walked = walk_pair(cell, neighbour);
      if (walked.end == PairEnd::Reached)
        finish(cell, neighbour, std::move(walked), Clock::now() - t0, stack, component);
      else
        deferred.push_back({cell, neighbour, std::move(walked), Clock::now() - t0});
    }
  }

  /// The depth-first search of a deferred pair, unless the pair got linked from its other side meanwhile.
  void search_deferred(const Deferred& pair, std::vector<Expansion>& stack, int component) {
    if (linked(pair.cell, pair.neighbour)) {
      count_pair(pair.outcome.evaluated, pair.took);
      return;
    }
    const Clock::time_point t0 = Clock::now();
    PairOutcome outcome = search(pair.cell, pair.neighbour);
    outcome.add_work_of(pair.outcome);
    finish(pair.cell, pair.neighbour, std::move(outcome), pair.took + (Clock::now() - t0), stack, component);
  }

  /// Records a checked pair; a linked one becomes an edge of G, and a new cell goes onto the stack.
  void finish(int cell, int neighbour, PairOutcome outcome, Clock::duration took, std::vector<Expansion>& stack,
              int component) {
    record(outcome, neighbour, component, took);
    if (outcome.end != PairEnd::Reached) return;
    edge_keys_.insert(edge_key(cell, neighbour));
    add_edge(cell, neighbour, outcome);
    if (result_.component[neighbour] < 0) {
      mark_reached(neighbour, outcome.reached, component);
      stack.push_back({neighbour, grid_.neighbours(neighbour, options_.eight_neighbours)});
    }
  }

  bool linked(int a, int b) const { return edge_keys_.count(edge_key(a, b)) > 0; }

  /// Algorithm 2 between a reached cell and its neighbour. In the IkWalk variant a pair into a reached
  /// cell, which can only add an edge, gets the smaller edge budget (a failing search spends all of it).
  /// The other variants keep the full budget, so they search as the paper does: the paper's random
  /// first step is drawn per search, and one more search (from the other side of a pair that the smaller
  /// budget failed) would shift the draws of every later one.
  PairOutcome search(int cell, int neighbour) {
    const bool edge_only = result_.component[neighbour] >= 0 && options_.variant == SearchVariant::IkWalk;
    const std::int64_t budget = edge_only ? std::min(options_.max_jcells_per_edge, options_.max_jcells_per_pair)
                                          : options_.max_jcells_per_pair;
    return search_.connect(lattice_[cell], cell, neighbour, budget);
  }

  /// The IkWalk variant's straight lattice walks, which link most pairs with a handful of J-cells, each
  /// tried when the one before fails: to the neighbour's own J-cell when it has one; to one
  /// least-squares step toward the neighbour's centre (a few microseconds); to the IK solution there,
  /// seeded from the cell's J-cell (tens of microseconds). Exhausted when all fail.
  PairOutcome walk_pair(int cell, int neighbour) {
    const Lattice& from = lattice_[cell];
    PairOutcome out;  // the last walk, with the J-cells and rejections of all
    auto walk_to = [&](const std::optional<Lattice>& to) {
      if (!to) return false;
      PairOutcome walked = search_.walk(from, *to, cell, neighbour);
      walked.add_work_of(out);
      out = std::move(walked);
      return out.end == PairEnd::Reached;
    };
    if (result_.component[neighbour] >= 0 && walk_to(lattice_[neighbour])) return out;
    // The walk stops where it enters the neighbour, so the guess itself need not meet the constraints.
    if (walk_to(search_.nearest(search_.step_toward(from, neighbour)))) return out;
    ConstraintViolation why = ConstraintViolation::None;
    if (const std::optional<Eigen::VectorXd> q = cell_ik(neighbour, search_.configuration(from), why, nullptr, true))
      walk_to(search_.snap(*q, neighbour));
    return out;
  }

  std::uint64_t edge_key(int a, int b) const {
    return static_cast<std::uint64_t>(std::min(a, b)) * static_cast<std::uint64_t>(grid_.size()) +
           static_cast<std::uint64_t>(std::max(a, b));
  }

  void add_edge(int from, int to, const PairOutcome& outcome) {
    result_.edges.emplace_back(from, to);
    if (!keep_chains_) return;
    std::vector<Eigen::VectorXd> chain;
    chain.reserve(outcome.chain.size());
    for (const Lattice& x : outcome.chain) chain.push_back(search_.configuration(x));
    result_.edge_chains.push_back(std::move(chain));
  }

  /// Counts a checked pair with its J-cells and time.
  void count_pair(std::int64_t evaluated, Clock::duration took) {
    FeasibilityResult& r = result_;
    ++r.pairs_checked;
    r.jcells_visited += evaluated;
    const std::int64_t most = std::numeric_limits<std::int32_t>::max();
    r.pair_jcells.push_back(static_cast<std::int32_t>(std::min(evaluated, most)));
    r.pair_us.push_back(std::chrono::duration<float, std::micro>(took).count());
  }

  void record(const PairOutcome& outcome, int target, int component, Clock::duration took) {
    FeasibilityResult& r = result_;
    count_pair(outcome.evaluated, took);
    if (outcome.end == PairEnd::Exhausted) ++r.pairs_exhausted;
    if (outcome.end == PairEnd::BudgetReached) ++r.pairs_budget_reached;
    if (component == 0 && outcome.end != PairEnd::Reached) {  // why the start's component did not get there
      for (int v = 0; v < detail::kNumViolations; ++v) counts_[target][v] += outcome.violations[v];
      if (outcome.end == PairEnd::BudgetReached) budget_hit_[target] = true;
    }
    if (progress_ && r.pairs_checked % kProgressEveryPairs == 0)
      progress_("feasibility", static_cast<double>(reached_) / grid_.size());
  }


  /// An independent IK at every cell outside component 0, seeded from the nearest reached cell.
  void classify_unconnected() {
    std::vector<bool> reached(grid_.size());
    for (int cell = 0; cell < grid_.size(); ++cell) reached[cell] = result_.component[cell] >= 0;
    const std::vector<int> nearest = detail::nearest_reached(grid_, reached);
    for (int cell = 0; cell < grid_.size(); ++cell) {
      if (result_.component[cell] >= 0) continue;
      const Eigen::VectorXd seed = nearest[cell] >= 0 ? search_.configuration(lattice_[nearest[cell]]) : q_start_;
      ConstraintViolation why = ConstraintViolation::None;
      if (std::optional<Eigen::VectorXd> q = cell_ik(cell, seed, why)) {
        cell_ik_ok_[cell] = true;
        ik_q_[cell] = *q;
      } else {
        counts_[cell][static_cast<int>(why)] += 1;
      }
    }
  }

  /// Cut-off cells that IK reaches seed further components, so a split surface shows its pieces.
  void grow_cut_off_components() {
    int component = 1;
    for (int cell = 0; cell < grid_.size(); ++cell) {
      if (!cell_ik_ok_[cell] || result_.component[cell] >= 0 || cancelled()) continue;
      if (std::optional<Lattice> x = search_.snap(ik_q_[cell], cell)) grow_component(cell, *x, component++);
    }
  }

  /// Groups the cells outside component 0 into 4-connected regions of one kind (no IK / cut off).
  void build_regions(bool started) {
    FeasibilityResult& r = result_;
    auto no_ik = [&](int cell) { return r.component[cell] < 0 && !cell_ik_ok_[cell]; };
    std::vector<bool> done(grid_.size(), false);
    for (int seed = 0; seed < grid_.size(); ++seed) {
      if (done[seed] || r.component[seed] == 0) continue;
      UnreachableRegion region;
      ViolationCounts counts{};
      bool budget = false;
      const bool kind = no_ik(seed);
      std::vector<int> queue{seed};
      done[seed] = true;
      for (std::size_t i = 0; i < queue.size(); ++i) {
        const int cell = queue[i];
        region.cells.push_back(cell);
        for (int v = 0; v < detail::kNumViolations; ++v) counts[v] += counts_[cell][v];
        budget = budget || budget_hit_[cell];
        for (int n : grid_.neighbours(cell, false))
          if (!done[n] && r.component[n] != 0 && no_ik(n) == kind) {
            done[n] = true;
            queue.push_back(n);
          }
      }
      region.status = kind ? CellStatus::NoIk
                           : !started ? CellStatus::Unreached
                                      : budget ? CellStatus::BudgetReached : CellStatus::Exhausted;
      region.cause = most_frequent(counts);
      region.kind = kind ? "no_configuration_within_alpha" : "not_connected";
      region.evidence["budget_reached"] = budget ? 1.0 : 0.0;
      region.blocking = explain(region.status, region.cause);
      describe(region);
      for (int cell : region.cells) {
        r.status[cell] = region.status;
        r.cause[cell] = region.cause;
      }
      r.regions.push_back(std::move(region));
    }
    std::stable_sort(r.regions.begin(), r.regions.end(),
                     [](const UnreachableRegion& a, const UnreachableRegion& b) { return a.cells.size() > b.cells.size(); });
  }

  void describe(UnreachableRegion& region) const {
    region.uv_min = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    region.uv_max = -region.uv_min;
    const Eigen::Vector2d half(0.5 * grid_.du(), 0.5 * grid_.dv());
    for (int cell : region.cells) {
      region.uv_min = region.uv_min.cwiseMin(grid_.cell(cell).uv - half);
      region.uv_max = region.uv_max.cwiseMax(grid_.cell(cell).uv + half);
    }
    std::ostringstream text;
    const char* kind = region.status == CellStatus::NoIk ? "unreachable (no IK)" : "cut off";
    text << region.cells.size() << " of " << grid_.size() << " cells " << kind << ": u " << format_m(region.uv_min.x())
         << "-" << format_m(region.uv_max.x()) << " m, v " << format_m(region.uv_min.y()) << "-"
         << format_m(region.uv_max.y()) << " m; " << explain(region.status, region.cause);
    region.reason = text.str();
  }

  void count_components() {
    int largest = -1;
    for (int c : result_.component) largest = std::max(largest, c);
    result_.num_components = largest + 1;
  }

  void finish_cancelled() {
    result_.feasible = false;
    result_.reason = "cancelled";
    count_components();
    fill_configurations();
  }

  void fill_configurations() {
    for (int cell = 0; cell < grid_.size(); ++cell)
      if (result_.component[cell] >= 0) result_.cell_q[cell] = search_.configuration(lattice_[cell]);
  }

  const TaskConstraintEvaluator& constraints_;
  const UvGrid& grid_;
  FeasibilityOptions options_;
  Eigen::VectorXd q_start_;
  const ProgressCallback& progress_;
  const std::atomic<bool>* cancel_;
  detail::JCellSearch search_;
  bool keep_chains_;
  FeasibilityResult result_;
  std::vector<Lattice> lattice_;          // per cell: its J-cell (valid where component >= 0)
  std::vector<bool> cell_ik_ok_;          // per cell: the independent IK found a configuration
  std::vector<Eigen::VectorXd> ik_q_;     // per cell: that configuration
  std::vector<bool> budget_hit_;          // per cell: a search from component 0 toward it ran out of budget
  std::vector<ViolationCounts> counts_;   // per cell: rejected J-cells (or the IK's violation) by kind
  std::unordered_set<std::uint64_t> edge_keys_;  // pairs linked in G
  int reached_ = 0;                       // cells with a configuration
  std::string start_failure_;
};

}  // namespace

FeasibilityChecker::FeasibilityChecker(const TaskConstraintEvaluator& constraints, const RobotModel& robot,
                                       const FeasibilityOptions& options)
    : constraints_(constraints), robot_(robot), options_(options) {
  if (!(std::isfinite(options.step) && options.step > 0))
    throw InvalidInputError("feasibility step must be > 0 rad, got " + std::to_string(options.step));
  if (options.max_jcells_per_pair <= 0)
    throw InvalidInputError("feasibility max_jcells_per_pair must be > 0, got " +
                            std::to_string(options.max_jcells_per_pair));
  if (options.max_jcells_per_edge <= 0)
    throw InvalidInputError("feasibility max_jcells_per_edge must be > 0, got " +
                            std::to_string(options.max_jcells_per_edge));
  if (!(std::isfinite(options.max_joint_step) && options.max_joint_step > 0))
    throw InvalidInputError("feasibility max_joint_step must be > 0 rad, got " + std::to_string(options.max_joint_step));
  if (robot.dof() != constraints.robot().dof())
    throw InvalidInputError("the feasibility checker's robot has " + std::to_string(robot.dof()) +
                            " joints, the constraint evaluator's " + std::to_string(constraints.robot().dof()));
  if (constraints.task().offset_tolerance == 0 && std::abs(constraints.joint_step() - options.step) > 1e-12)
    throw InvalidInputError("the constraint evaluator derived its offset tolerance from a joint step of " +
                            std::to_string(constraints.joint_step()) + " rad but feasibility step is " +
                            std::to_string(options.step) + " rad: pass the same step to both");
}

FeasibilityResult FeasibilityChecker::run(const Eigen::VectorXd& q_start, int start_cell, bool keep_chains,
                                          const ProgressCallback& progress, const std::atomic<bool>* cancel) const {
  if (q_start.size() != robot_.dof() || !q_start.allFinite())
    throw InvalidInputError("q_start must have " + std::to_string(robot_.dof()) + " finite entries, got " +
                            std::to_string(q_start.size()));
  const int cells = constraints_.grid().size();
  if (start_cell < -1 || start_cell >= cells)
    throw InvalidInputError("start_cell must be -1 or in [0, " + std::to_string(cells) + "), got " +
                            std::to_string(start_cell));
  if (cells == 0) {
    FeasibilityResult empty;
    empty.reason = "the uv grid has no cells";
    return empty;
  }
  if (options_.variant == SearchVariant::Continuation)
    return detail::run_continuation(constraints_, options_, q_start, start_cell, keep_chains, progress, cancel);
  return FeasibilityRun(constraints_, options_, q_start, keep_chains, progress, cancel).run(start_cell);
}

PairCheck FeasibilityChecker::check_pair(const Eigen::VectorXd& q_from, int from_cell, int to_cell,
                                         bool keep_chain) const {
  const UvGrid& grid = constraints_.grid();
  if (from_cell < 0 || from_cell >= grid.size() || to_cell < 0 || to_cell >= grid.size())
    throw InvalidInputError("check_pair cells must be in [0, " + std::to_string(grid.size()) + "), got " +
                            std::to_string(from_cell) + " and " + std::to_string(to_cell));
  const std::vector<int> neighbours = grid.neighbours(from_cell, options_.eight_neighbours);
  if (std::find(neighbours.begin(), neighbours.end(), to_cell) == neighbours.end())
    throw InvalidInputError("check_pair: cell " + std::to_string(to_cell) + " is not a neighbour of cell " +
                            std::to_string(from_cell));
  const ConstraintCheck origin = constraints_.check(q_from);
  if (!origin.ok() || origin.cell != from_cell)
    throw InvalidInputError("check_pair: q_from must meet the task constraints over cell " +
                            std::to_string(from_cell) + " (violation: " + to_string(origin.violation) +
                            ", cell " + std::to_string(origin.cell) + ")");
  detail::JCellSearch search(constraints_, options_, q_from, keep_chain);
  const PairOutcome outcome = search.connect(Lattice{}, from_cell, to_cell, options_.max_jcells_per_pair);
  PairCheck out;
  out.jcells_visited = outcome.evaluated;
  out.status = outcome.end == PairEnd::Reached  ? CellStatus::Connected
               : outcome.end == PairEnd::Exhausted ? CellStatus::Exhausted
                                                   : CellStatus::BudgetReached;
  if (outcome.end == PairEnd::Reached) out.q = search.configuration(outcome.reached);
  for (const Lattice& x : outcome.chain) out.chain.push_back(search.configuration(x));
  return out;
}

}  // namespace freecover
