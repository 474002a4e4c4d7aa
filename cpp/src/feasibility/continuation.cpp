// Stage B by continuation. Each uv-cell gets one configuration (a node of G): the IK at the cell centre
// (the aimed point TCP + d * a on the centre, a = -b, or tilted within alpha where that has no solution),
// seeded from the configuration of the neighbour it is reached from (its joints near a limit backed off
// the limit) and pulled, in the null space, toward
// the start posture. The pull makes a node nearly a function of its cell, whatever route reached it, so
// the nodes of neighbouring cells agree and the arm does not drift along its self-motion into a limit.
// An edge (a, b) of G is the straight joint-space line from a's node to b's node, accepted when no joint
// moves more than max_joint_step and every point of it one joint step apart meets the task constraints:
// edges therefore compose, and any walk on G is a continuous joint path within offset, alpha and limits.
// Cells the growth from the start does not reach get IK from diverse seeds; a success starts a further
// component, which merges with the others wherever an edge links them. A piece left apart is grown again
// as a patch of G whose nodes drift along the self-motion from the piece's posture to the start's (one
// posture where a cell is reached in two, the chain of nodes between them); where the best patch still
// leaves a piece apart (in a third posture), further patches follow, each grown from that piece into the
// last patch. Where a rescue kept its first
// seed's solution while another lay nearer its neighbour's node, all but the growth from the start (which no
// rescue changes) runs once more keeping the nearest (a start the start posture gives no IK at comes from
// the diverse seeds). What stays apart is
// reported as "no configuration within alpha" (with the seeds and the best residuals) or "not connected"
// (with the blocking pair and the joint or constraint that blocks).
#include "feasibility/continuation.hpp"
#include "geometry/angle.hpp"
#include "robot/limit_margin.hpp"
#include "text.hpp"

#include "freecover/robot/ik.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <unordered_set>

namespace freecover::detail {

namespace {

// rad: nodes stay this far inside the position limits. The timed trajectory is a spline through the
// nodes, which swings past a knot where a joint turns back from a limit it held over several cells
// (0.02 rad past the knot measured on the bundled cone and vase).
constexpr double kLimitMargin = 0.03;
// Of alpha: the tilt a node may take. The timed trajectory between two nodes bows off the straight joint
// motion Stage B checked, and its tilt with it: 0.2-0.5 deg measured on the bundled jobs with nodes at
// 0.98 alpha, so 15 % of alpha is kept for it.
constexpr double kConeShare = 0.85;
// Shares of kConeShare * alpha tried in turn where the tool axis cannot lie on the normal: the IK's pull
// toward the posture moves the tilt anywhere inside the cone, so the smallest cone that works keeps it low.
constexpr double kConeSteps[] = {0.25, 0.5, 1.0};
constexpr double kAimShift = 0.4;      // of a cell: how far from the centre an aim may move (it stays in the cell)
constexpr double kSeedSpread = 0.6;    // rad: how far the diverse seeds move a joint from the start posture
constexpr int kSpreadJoints = 5;       // joints 2..6 (after the base joint) get spread seeds
constexpr int kStartCandidates = 16;
// A step from a neighbour's configuration is local: a descent that needs more iterations, or a restart
// away from its seed, is no continuation (and a failing one would cost 300 iterations).
constexpr int kLocalIterations = 40;
constexpr int kLocalStallSteps = 8;  // IkOptions::stall_steps of such a step: 8 lost none of its successes
constexpr int kProgressEveryCells = 64;
// Where a configuration collides, the last joint is turned so the wrist rolls its housing away (the spray
// is symmetric about the tool axis): by +-1, +-2, ... rolls of kRollShare * max_joint_step up to kMaxRoll,
// the least that clears. A roll within max_joint_step keeps an edge to the neighbour's node, and the nodes
// continued from a rolled one drift back (kDrift a cell) where that clears, so a rolled region shrinks
// toward the contact and rolls back in steps G links (rolls of 0.3 then 1.2 rad, held by the nodes beyond,
// left corner/arr2 with 114 edges fewer than without collisions).
constexpr double kRollShare = 0.85;
constexpr double kMaxRoll = 2.4;  // rad
// Of max_joint_step: how far a cell's node may drift along the self-motion toward a reference posture
// (the regrowths that join two pieces held in different postures).
constexpr double kDrift = 0.5;
// Of alpha: the tilt a patch's edges may take between their nodes. Its drifting nodes move the arm along
// the self-motion, and the timed curve between them bowed 0.02 deg past alpha on a patch whose edges were
// held to alpha itself (wavy_panel-reg-noise-upright-mm of the corpus).
constexpr double kPatchEdgeShare = 0.95;
// The IK toward a neighbour starts from the neighbour's node with the joints near a limit backed off it:
// a seed at a limit held the joint there (63 % of the local steps ended at the iteration cap before the
// null-space pull settled) until the growth had to flip posture. Joints within kBackOffBand of a limit move
// kBackOffShare * max_joint_step inward (0.85 lost cove_corner-irr-noise-upright_side~1.17-mm of the
// corpus); the edge is still tested from the node itself.
constexpr double kBackOffBand = 0.8;  // rad
constexpr double kBackOffShare = 0.43;

/// How the straight line between two configurations fared.
struct LinkCheck {
  bool ok = false;
  ConstraintViolation violation = ConstraintViolation::None;  ///< the first failing point's
  int joint = -1;           ///< the joint that moves too far (violation None), else -1
  double joint_move = 0.0;  ///< rad, the largest joint move
  double at = 0.0;          ///< fraction of the line where the first point failed
  std::int64_t checks = 0;  ///< points evaluated
};

/// The best an IK from many seeds got at a cell.
struct Attempts {
  int seeds = 0;
  double position_error = std::numeric_limits<double>::infinity();  ///< m
  double orientation_error = std::numeric_limits<double>::infinity();  ///< rad
  std::string reason;  ///< the IK's word on the best attempt
  ConstraintViolation violation = ConstraintViolation::None;  ///< when the IK met the pose but the check failed
};

/// A point of a cell the tool may aim at, with the surface normal there (toward the tool).
struct Aim {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
};

class UnionFind {
 public:
  int add() {
    parent_.push_back(static_cast<int>(parent_.size()));
    return parent_.back();
  }
  int find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

class ContinuationRun {
 public:
  /// With a `reference` (an earlier run's G), the growth is a patch of it: each new node drifts toward the
  /// reference node of its cell (kDrift a cell) instead of holding the start posture, a reference node
  /// outside the start's reference component that links to the patch is taken over and not grown from,
  /// and the cells the patch does not reach keep their reference nodes and edges.
  ContinuationRun(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
                  const Eigen::VectorXd& q_start, bool keep_chains, const ProgressCallback& progress,
                  const std::atomic<bool>* cancel, const FeasibilityResult* reference = nullptr,
                  bool nearest_rescue = false)
      : constraints_(constraints), grid_(constraints.grid()), options_(options), robot_(inside_limits(constraints.robot(), kLimitMargin)),
        keep_chains_(keep_chains), progress_(progress), cancel_(cancel), reference_(reference), node_(grid_.size()),
        set_(grid_.size(), -1), adopted_(grid_.size(), false), rolled_(grid_.size(), false), attempts_(grid_.size()),
        nearest_rescue_(nearest_rescue) {
    const JointLimits& limits = robot_.limits();
    home_ = q_start.cwiseMax(limits.lower).cwiseMin(limits.upper);
    aim_tool_ = constraints.tool() * Eigen::Translation3d(0, 0, constraints.task().offset);
    FeasibilityResult& r = result_;
    r.component.assign(grid_.size(), -1);
    r.cell_q.assign(grid_.size(), Eigen::VectorXd());
    r.status.assign(grid_.size(), CellStatus::Unreached);
    r.cause.assign(grid_.size(), ConstraintViolation::None);
    r.offset_tolerance = constraints.offset_tolerance();
  }

  FeasibilityResult run(int start_cell) {
    start(start_cell);
    return finish();
  }

  /// run()'s first part: the start cell's node (from the start posture, else from the diverse seeds) and
  /// the growth from it. A copy made here finishes as the original would, but for keep_nearest().
  void start(int start_cell) {
    FeasibilityResult& r = result_;
    for (int candidate : start_candidates(constraints_, home_, start_cell, kStartCandidates)) {
      if (std::optional<Eigen::VectorXd> q = start_node(candidate)) {
        r.start_cell = candidate;
        // The posture the IK is pulled toward from here on: the arm's at the start cell (the job's start
        // configuration may hold the tool quite otherwise, e.g. pointing down for a part facing the robot).
        home_ = *q;
        grow(candidate, std::move(*q), sets_.add());
        break;
      }
      if (start_failure_.empty()) {
        r.start_cell = candidate;
        start_failure_ = "no IK at the start cell" + name_cell(grid_, candidate) + ": " + attempts_[candidate].reason + "; ";
      }
    }
    if (cancelled()) return;
    if (r.start_cell >= 0 && !node_[r.start_cell]) wide_start(r.start_cell);
    if (r.start_cell >= 0 && !node_[r.start_cell]) r.start_cell = -1;
  }

  /// run()'s second part: the rest rescued and grown from, the components and the verdict.
  FeasibilityResult finish() {
    FeasibilityResult& r = result_;
    if (cancelled()) return finish_cancelled();
    if (reference_ && r.start_cell >= 0) adopt_the_rest();
    if (r.start_cell >= 0 || !options_.verdict_only) rescue();  // without a start the verdict is no
    if (cancelled()) return finish_cancelled();
    label_components();
    build_regions();
    r.feasible = r.start_cell >= 0 && r.regions.empty();
    if (!r.feasible) r.reason = (r.start_cell < 0 ? start_failure_ : "") + regions_summary(r);
    if (progress_) progress_("feasibility", 1.0);
    return std::move(r);
  }

  /// From here on a rescued cell keeps its solution nearest its neighbour's node (as with nearest_rescue).
  void keep_nearest() { nearest_rescue_ = true; }

  /// Whether a rescue (first solutions kept) found another solution nearer the nearest reached cell's node
  /// by more than max_joint_step: a run keeping the nearest ones may join what this one left apart.
  bool nearer_posture() const { return nearer_posture_; }

  /// For a run whose nearer_posture() nobody reads: a rescue keeping its first solution stops there.
  void ignore_nearer_posture() { look_for_nearer_ = false; }

 private:
  bool cancelled() const { return cancel_ != nullptr && cancel_->load(); }

  /// The cell's centre, and (with `toward`, a uv direction) the point kAimShift of a cell from it that way.
  /// The normal is the one the task check measures alpha against there (MeshIndex::surface_normal).
  std::optional<Aim> aim(int cell, const Eigen::Vector2d& toward = Eigen::Vector2d::Zero()) const {
    const UvCell& c = grid_.cell(cell);
    const Eigen::Vector2d step =
        toward.isZero() ? Eigen::Vector2d::Zero()
                        : Eigen::Vector2d(kAimShift * toward.normalized().cwiseProduct(Eigen::Vector2d(grid_.du(), grid_.dv())));
    const std::optional<SurfacePoint> p = grid_.surface_at(c.uv + step);
    if (!p || grid_.cell_at(c.uv + step) != cell) return std::nullopt;
    return Aim{p->point, constraints_.normal_sign() * constraints_.mesh().surface_normal(p->face, p->barycentric)};
  }

  /// The uv direction from cell a's centre to cell b's.
  Eigen::Vector2d direction(int a, int b) const { return grid_.cell(b).uv - grid_.cell(a).uv; }

  /// The IK aiming at `target` of a cell in `mode` from `seed`, pulled toward `posture`; the node when it
  /// meets the constraints over that cell. Every try is remembered in the cell's Attempts. `unsolved`, if
  /// given, tells whether the IK itself failed (it never met the pose, whatever the posture: the pull
  /// toward the posture starts once the pose is met).
  std::optional<Eigen::VectorXd> solve(int cell, const Aim& goal, const Eigen::VectorXd& seed,
                                       const Eigen::VectorXd& posture, IkMode mode, double cone_share = 1.0,
                                       bool local = false, bool* unsolved = nullptr) {
    const Eigen::Isometry3d seed_aim = robot_.fk(seed) * aim_tool_;
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.linear() = Eigen::Quaterniond::FromTwoVectors(seed_aim.linear().col(2), -goal.normal).toRotationMatrix() *
                      seed_aim.linear();
    target.translation() = goal.point;
    IkOptions ik;
    ik.tool = aim_tool_;
    ik.mode = mode;
    ik.cone_angle = cone_share * kConeShare * constraints_.task().max_angle;
    ik.posture = posture;
    if (local) {
      ik.max_iterations = kLocalIterations;
      ik.restarts = 0;
      ik.stall_steps = kLocalStallSteps;
    }
    const IkResult solved = solve_ik(robot_, target, seed, ik);
    Attempts& a = attempts_[cell];
    ++a.seeds;
    if (unsolved) *unsolved = !solved.success;
    if (!solved.success) {
      if (solved.position_error < a.position_error ||
          (solved.position_error == a.position_error && solved.orientation_error < a.orientation_error)) {
        a.position_error = solved.position_error;
        a.orientation_error = solved.orientation_error;
        a.reason = solved.reason;
      }
      return std::nullopt;
    }
    const ConstraintCheck check = constraints_.check(solved.q);
    if (check.ok() && check.cell == cell) {
      rolled_[cell] = false;
      return solved.q;
    }
    if (check.violation == ConstraintViolation::Collision)
      if (std::optional<Eigen::VectorXd> rolled = roll_away(cell, target, solved.q, ik)) {
        rolled_[cell] = true;
        return rolled;
      }
    a.position_error = 0;
    a.orientation_error = 0;
    a.violation = check.ok() ? ConstraintViolation::OutsideGrid : check.violation;
    a.reason = std::string("the IK meets the pose but the configuration fails the task check (") +
               to_string(a.violation) + ")";
    return std::nullopt;
  }

  /// A configuration that collides, rolled about the tool axis: the IK for the same aim from `q` with its
  /// last joint turned (seed and posture) by the rolls of kRollShare * max_joint_step, smallest first and
  /// each way, up to kMaxRoll; the first that passes the task check.
  std::optional<Eigen::VectorXd> roll_away(int cell, const Eigen::Isometry3d& target, const Eigen::VectorXd& q, IkOptions ik) {
    const int last = robot_.dof() - 1;
    const JointLimits& limits = robot_.limits();
    const double unit = kRollShare * options_.max_joint_step;
    for (int turns = 1; turns * unit <= kMaxRoll + 1e-9; ++turns)
      for (const double roll : {turns * unit, -turns * unit}) {
        Eigen::VectorXd seed = q;
        seed[last] = std::clamp(q[last] + roll, limits.lower[last], limits.upper[last]);
        if (std::abs(seed[last] - q[last]) < std::abs(roll) - 0.5 * unit) continue;  // the limit leaves no such roll
        ik.posture = seed;
        const IkResult solved = solve_ik(robot_, target, seed, ik);
        if (!solved.success) continue;
        const ConstraintCheck check = constraints_.check(solved.q);
        if (check.ok() && check.cell == cell) return solved.q;
      }
    return std::nullopt;
  }

  /// The start cell's node: from the start posture, the tool axis on the normal, else tilted.
  std::optional<Eigen::VectorXd> start_node(int cell) {
    const std::optional<Aim> centre = aim(cell);
    if (!centre) return std::nullopt;
    for (IkMode mode : {IkMode::FreeToolZ, IkMode::ToolZCone})
      for (const Eigen::VectorXd& seed : {home_, turned_toward(home_, cell)})
        if (std::optional<Eigen::VectorXd> q = solve(cell, *centre, seed, home_, mode)) return q;
    return std::nullopt;
  }

  /// Where no start candidate has a node from the start posture: the first candidate's node from the
  /// diverse seeds, the solution nearest the start posture, grown from as the start (the start posture
  /// can hold a joint at its limit where other postures reach the cell: wavy_panel-irr-upright_side).
  void wide_start(int cell) {
    const std::optional<Aim> centre = aim(cell);
    if (!centre) return;
    const std::vector<int> none(grid_.size(), -1);
    std::optional<Eigen::VectorXd> q = solutions(cell, *centre, diverse_seeds(cell, none), &home_).nearest;
    if (!q) return;
    home_ = *q;
    grow(cell, std::move(*q), sets_.add());
  }

  /// An existence test from `seed` (tilted within alpha, pulled toward the seed), then the same solution
  /// polished toward the tool axis on the normal when that also works.
  std::optional<Eigen::VectorXd> solve_any(int cell, const Aim& goal, const Eigen::VectorXd& seed) {
    std::optional<Eigen::VectorXd> q = solve(cell, goal, seed, seed, IkMode::ToolZCone);
    if (!q) return q;
    if (std::optional<Eigen::VectorXd> upright = solve(cell, goal, *q, *q, IkMode::FreeToolZ)) return upright;
    return q;
  }

  /// `q` with the base joint turned toward the cell's centre (a revolute base about z).
  Eigen::VectorXd turned_toward(const Eigen::VectorXd& q, int cell) const {
    Eigen::VectorXd turned = q;
    const Eigen::Vector3d p = grid_.cell(cell).point;
    const JointLimits& limits = robot_.limits();
    turned[0] = std::clamp(std::atan2(p.y(), p.x()), limits.lower[0], limits.upper[0]);
    return turned;
  }

  /// The straight line from a to b: no joint moves more than max_joint_step, and every point on it one
  /// joint step apart meets the task constraints (the ends are nodes, checked already).
  LinkCheck link(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    LinkCheck out;
    const Eigen::VectorXd move = b - a;
    Eigen::Index joint = 0;
    out.joint_move = move.cwiseAbs().maxCoeff(&joint);
    if (out.joint_move > options_.max_joint_step) {
      out.joint = static_cast<int>(joint);
      return out;
    }
    const int steps = std::max(1, static_cast<int>(std::ceil(out.joint_move / options_.step - 1e-9)));
    const Eigen::VectorXd step = move / steps;
    for (int i = 1; i < steps; ++i) {
      const double t = static_cast<double>(i) / steps;
      const ConstraintCheck check = constraints_.check(a + t * move, step);
      ++out.checks;
      const bool tilted = reference_ && check.ok() && check.angle > kPatchEdgeShare * constraints_.task().max_angle;
      if (!check.ok() || tilted) {
        out.violation = tilted ? ConstraintViolation::Angle : check.violation;
        out.at = t;
        return out;
      }
    }
    out.ok = true;
    return out;
  }

  /// A node for the unreached `cell` from its reached neighbour's node (the IK seeded from it backed_off the
  /// limits), linked to it: the tool axis on the
  /// normal first, then tilted; pulled toward the start posture first, then (from a rolled node) toward
  /// the neighbour's drifted toward that first answer, then toward the neighbour's. A node continued from
  /// a rolled one is rolled itself (rolled_) until the start posture's pull links again.
  /// Near the edge of reach the aim moves inside the cell, toward `from` first (any point of a cell covers it).
  std::optional<Eigen::VectorXd> reach(int cell, int from) {
    const Eigen::VectorXd& q_from = *node_[from];
    const Eigen::VectorXd seed =
        backed_off(q_from, robot_.limits(), kBackOffBand, kBackOffShare * options_.max_joint_step);
    for (const Eigen::Vector2d& toward : aim_directions(cell, from)) {
      const std::optional<Aim> goal = aim(cell, toward);
      if (!goal) continue;
      for (double cone : {0.0, kConeSteps[0], kConeSteps[1], kConeSteps[2]}) {
        const IkMode mode = cone > 0 ? IkMode::ToolZCone : IkMode::FreeToolZ;
        bool unsolved = false;
        std::optional<Eigen::VectorXd> q =
            solve(cell, *goal, seed, posture_for(cell, q_from), mode, cone, /*local=*/true, &unsolved);
        if (q && test_pair(from, cell, q_from, *q).ok) return q;
        // A local IK that never met the pose fails alike pulled toward q_from (the same descent): counted
        // as tried, not run again.
        if (unsolved) {
          ++attempts_[cell].seeds;
          continue;
        }
        if (q && rolled_[from]) {
          q = solve(cell, *goal, seed, drifted(q_from, *q), mode, cone, /*local=*/true);
          if (q && test_pair(from, cell, q_from, *q).ok) {
            rolled_[cell] = true;
            return q;
          }
        }
        q = solve(cell, *goal, seed, q_from, mode, cone, /*local=*/true);
        if (q && test_pair(from, cell, q_from, *q).ok) {
          rolled_[cell] = rolled_[cell] || rolled_[from];
          return q;
        }
      }
    }
    return std::nullopt;
  }

  /// q_from moved toward `target` by at most kDrift * max_joint_step (largest joint): the posture that
  /// carries the arm from one posture to another over several cells, each step linkable.
  Eigen::VectorXd drifted(const Eigen::VectorXd& q_from, const Eigen::VectorXd& target) const {
    const Eigen::VectorXd move = target - q_from;
    const double largest = move.cwiseAbs().maxCoeff();
    const double drift = kDrift * options_.max_joint_step;
    return largest > drift ? Eigen::VectorXd(q_from + move * (drift / largest)) : target;
  }

  /// The uv directions reach() moves the aim in, in turn: none (the centre), toward `from`, then each
  /// side of the cell but the one toward `from` (tried already: a 4-neighbour lies along a side).
  std::vector<Eigen::Vector2d> aim_directions(int cell, int from) const {
    const Eigen::Vector2d toward = direction(cell, from).normalized();
    std::vector<Eigen::Vector2d> out{Eigen::Vector2d::Zero(), toward};
    for (const Eigen::Vector2d& side : {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1),
                                        Eigen::Vector2d(0, -1)})
      if ((side - toward).norm() > 1e-9) out.push_back(side);
    return out;
  }

  /// The posture the IK at `cell`, reached from q_from, is pulled toward: the start posture, or with a
  /// reference there, q_from moved toward it by at most kDrift (largest joint), so the arm follows its
  /// self-motion over several cells from one posture to another.
  Eigen::VectorXd posture_for(int cell, const Eigen::VectorXd& q_from) const {
    if (!reference_ || reference_->cell_q[cell].size() == 0) return home_;
    return drifted(q_from, reference_->cell_q[cell]);
  }

  /// The reference node of the unreached `cell`, outside the reference component the patch starts in
  /// (that one is grown anew), taken over when the straight line from `from`'s node to it passes.
  bool adopt(int cell, int from) {
    if (!reference_ || reference_->cell_q[cell].size() == 0) return false;
    if (reference_->component[cell] == reference_->component[result_.start_cell]) return false;
    if (!test_pair(from, cell, *node_[from], reference_->cell_q[cell]).ok) return false;
    place(cell, reference_->cell_q[cell], set_[from]);
    adopted_[cell] = true;
    add_edge(from, cell);
    return true;
  }

  /// After the patch's growth: every cell it left keeps its reference node, every reference edge between
  /// two reference nodes is kept, and the patch's nodes are linked to the reference nodes beside them.
  void adopt_the_rest() {
    for (int cell = 0; cell < grid_.size(); ++cell)
      if (!node_[cell] && reference_->cell_q[cell].size() != 0) {
        place(cell, reference_->cell_q[cell], sets_.add());
        adopted_[cell] = true;
      }
    for (const auto& [a, b] : reference_->edges)
      if (adopted_[a] && adopted_[b] && edges_.count(key(a, b)) == 0) {
        add_edge(a, b);
        sets_.unite(set_[a], set_[b]);
      }
    for (int cell = 0; cell < grid_.size(); ++cell) {
      if (!node_[cell] || adopted_[cell]) continue;
      for (int n : grid_.neighbours(cell, options_.eight_neighbours))
        if (adopted_[n] && edges_.count(key(cell, n)) == 0 && test_pair(cell, n, *node_[cell], *node_[n]).ok) {
          add_edge(cell, n);
          sets_.unite(set_[cell], set_[n]);
        }
    }
  }

  /// link() between two cells' configurations, counted, and remembered when it fails.
  LinkCheck test_pair(int a, int b, const Eigen::VectorXd& qa, const Eigen::VectorXd& qb) {
    const auto t0 = std::chrono::steady_clock::now();
    const LinkCheck check = link(qa, qb);
    FeasibilityResult& r = result_;
    ++r.pairs_checked;
    r.jcells_visited += check.checks;
    r.pair_jcells.push_back(static_cast<std::int32_t>(check.checks));
    r.pair_us.push_back(std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (!check.ok) {
      ++r.pairs_exhausted;
      failures_.push_back({a, b, check});
    }
    return check;
  }

  void add_edge(int a, int b) {
    edges_.insert(key(a, b));
    result_.edges.emplace_back(a, b);
    if (!keep_chains_) return;
    const Eigen::VectorXd& qa = *node_[a];
    const Eigen::VectorXd move = *node_[b] - qa;
    const int steps = std::max(1, static_cast<int>(std::ceil(move.cwiseAbs().maxCoeff() / options_.step - 1e-9)));
    std::vector<Eigen::VectorXd> chain;
    for (int i = 0; i <= steps; ++i) chain.push_back(qa + (static_cast<double>(i) / steps) * move);
    result_.edge_chains.push_back(std::move(chain));
  }

  std::uint64_t key(int a, int b) const {
    return static_cast<std::uint64_t>(std::min(a, b)) * static_cast<std::uint64_t>(grid_.size()) +
           static_cast<std::uint64_t>(std::max(a, b));
  }

  /// Breadth-first growth from `root` (node q) in set `set`: unreached neighbours are reached by
  /// continuation, reached ones linked (which merges their sets).
  void grow(int root, Eigen::VectorXd q, int set) {
    place(root, std::move(q), set);
    std::deque<int> queue{root};
    while (!queue.empty()) {
      if (cancelled()) return;
      const int cell = queue.front();
      queue.pop_front();
      for (int n : grid_.neighbours(cell, options_.eight_neighbours)) {
        if (node_[n]) {
          if (edges_.count(key(cell, n)) == 0 && test_pair(cell, n, *node_[cell], *node_[n]).ok) {
            add_edge(cell, n);
            sets_.unite(set_[cell], set_[n]);
          }
          continue;
        }
        if (adopt(n, cell)) continue;  // a reference node: the patch ends there
        if (std::optional<Eigen::VectorXd> reached = reach(n, cell)) {
          place(n, std::move(*reached), set_[cell]);
          add_edge(cell, n);
          queue.push_back(n);
        }
      }
    }
  }

  void place(int cell, Eigen::VectorXd q, int set) {
    node_[cell] = std::move(q);
    set_[cell] = set;
    ++reached_;
    if (progress_ && reached_ % kProgressEveryCells == 0)
      progress_("feasibility", static_cast<double>(reached_) / grid_.size());
  }

  /// Seeds for a cell no growth reached: the nodes of its nearest reached cells, the start posture turned
  /// toward the cell, and that posture with one joint at a time moved by +-kSeedSpread.
  std::vector<Eigen::VectorXd> diverse_seeds(int cell, const std::vector<int>& nearest) const {
    std::vector<Eigen::VectorXd> seeds;
    if (nearest[cell] >= 0) seeds.push_back(*node_[nearest[cell]]);
    const Eigen::VectorXd turned = turned_toward(home_, cell);
    seeds.push_back(turned);
    const JointLimits& limits = robot_.limits();
    for (int j = 1; j <= std::min(kSpreadJoints, robot_.dof() - 1); ++j)
      for (double sign : {-1.0, 1.0}) {
        Eigen::VectorXd s = turned;
        s[j] = std::clamp(s[j] + sign * kSeedSpread, limits.lower[j], limits.upper[j]);
        seeds.push_back(s);
      }
    return seeds;
  }


  /// The first and the nearest of the solve_any solutions from each seed in turn, nearest to `toward`
  /// (largest joint difference; without it the first ends the search, and is the nearest); the first
  /// within max_joint_step ends the search.
  struct Solutions {
    std::optional<Eigen::VectorXd> first, nearest;
  };
  Solutions solutions(int cell, const Aim& goal, const std::vector<Eigen::VectorXd>& seeds,
                      const Eigen::VectorXd* toward) {
    Solutions out;
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::VectorXd& seed : seeds) {
      std::optional<Eigen::VectorXd> q = solve_any(cell, goal, seed);
      if (!q) continue;
      if (!out.first) out.first = q;
      const double distance = toward ? (*q - *toward).cwiseAbs().maxCoeff() : 0.0;
      if (distance < nearest) {
        nearest = distance;
        out.nearest = std::move(q);
      }
      if (nearest <= options_.max_joint_step) break;
    }
    return out;
  }

  /// IK from diverse seeds at every cell still without a node, aiming at its centre, then (from the
  /// nearest reached cell's node) at points toward each of its four sides; a success grows a further set.
  /// The first solution at the centre is kept, or with nearest_rescue the one nearest the nearest reached
  /// cell's node: the seeds land in several postures, and a piece grown from the nearest may join the
  /// others where the first's cannot (cone_segment-irr-noise-upright_side, seed 29: the first seed's
  /// posture, panda_joint5 3 rad from row 1's, left row 0 cut off; the nearest, 2.1 rad away, grows over
  /// all 156 cells).
  void rescue() {
    std::vector<bool> reached(grid_.size());
    for (int cell = 0; cell < grid_.size(); ++cell) reached[cell] = node_[cell].has_value();
    const std::vector<int> nearest = detail::nearest_reached(grid_, reached);
    for (int cell = 0; cell < grid_.size(); ++cell) {
      if (node_[cell] || cancelled()) continue;
      std::optional<Eigen::VectorXd> q;
      const std::vector<Eigen::VectorXd> seeds = diverse_seeds(cell, nearest);
      if (const std::optional<Aim> centre = aim(cell)) {
        // The nearest is wanted to keep it, or (keeping the first) to tell whether it lay elsewhere, until told.
        const bool wanted = nearest[cell] >= 0 && (nearest_rescue_ || (look_for_nearer_ && !nearer_posture_));
        Solutions found = solutions(cell, *centre, seeds, wanted ? &*node_[nearest[cell]] : nullptr);
        if (found.first && !nearest_rescue_ &&
            (*found.first - *found.nearest).cwiseAbs().maxCoeff() > options_.max_joint_step)
          nearer_posture_ = true;
        q = nearest_rescue_ ? std::move(found.nearest) : std::move(found.first);
      }
      for (const Eigen::Vector2d& side : {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1),
                                          Eigen::Vector2d(0, -1)}) {
        if (q) break;
        if (const std::optional<Aim> goal = aim(cell, side)) q = solve_any(cell, *goal, seeds.front());
      }
      if (q) grow(cell, std::move(*q), sets_.add());
      else if (options_.verdict_only) return;  // no, unless a later rescue grew into this cell: not looked for
    }
  }

  /// Components: the start cell's set is 0, the other sets follow in order of their first cell.
  void label_components() {
    FeasibilityResult& r = result_;
    std::vector<int> label(grid_.size() + 1, -1);
    // Component 0 is the start's; without a start the first set found is component 1.
    int next = r.start_cell >= 0 ? 0 : 1;
    if (r.start_cell >= 0) label[sets_.find(set_[r.start_cell])] = next++;
    for (int cell = 0; cell < grid_.size(); ++cell) {
      if (!node_[cell]) continue;
      int& l = label[sets_.find(set_[cell])];
      if (l < 0) l = next++;
      r.component[cell] = l;
      r.cell_q[cell] = *node_[cell];
      r.status[cell] = l == 0 ? CellStatus::Connected : CellStatus::Exhausted;
    }
    if (r.start_cell >= 0) r.status[r.start_cell] = CellStatus::Start;
    r.num_components = r.start_cell >= 0 ? next : next - 1;
    for (int cell = 0; cell < grid_.size(); ++cell)
      if (!node_[cell]) {
        r.status[cell] = CellStatus::NoIk;
        r.cause[cell] = attempts_[cell].violation != ConstraintViolation::None ? attempts_[cell].violation
                        : attempts_[cell].reason.find("joint limits") != std::string::npos
                            ? ConstraintViolation::JointLimits
                            : ConstraintViolation::NoSurfaceHit;
      }
  }

  /// Groups the cells outside component 0 into 4-connected regions of one kind and says why each is there.
  void build_regions() {
    FeasibilityResult& r = result_;
    std::vector<bool> done(grid_.size(), false);
    for (int seed = 0; seed < grid_.size(); ++seed) {
      if (done[seed] || r.component[seed] == 0) continue;
      UnreachableRegion region;
      region.status = r.status[seed];
      std::vector<int> queue{seed};
      done[seed] = true;
      for (std::size_t i = 0; i < queue.size(); ++i) {
        region.cells.push_back(queue[i]);
        for (int n : grid_.neighbours(queue[i], false))
          if (!done[n] && r.component[n] != 0 && r.status[n] == region.status) {
            done[n] = true;
            queue.push_back(n);
          }
      }
      if (region.status == CellStatus::NoIk)
        explain_unreachable(region);
      else
        explain_not_connected(region);
      describe(region);
      r.regions.push_back(std::move(region));
    }
    std::stable_sort(r.regions.begin(), r.regions.end(), [](const UnreachableRegion& a, const UnreachableRegion& b) {
      return a.cells.size() > b.cells.size();
    });
  }

  void explain_unreachable(UnreachableRegion& region) const {
    region.kind = result_.cause[region.cells.front()] == ConstraintViolation::Collision ? "collision"
                                                                                       : "no_configuration_within_alpha";
    int seeds = std::numeric_limits<int>::max();
    const Attempts* closest = &attempts_[region.cells.front()];
    for (int cell : region.cells) {
      seeds = std::min(seeds, attempts_[cell].seeds);
      if (attempts_[cell].position_error < closest->position_error) closest = &attempts_[cell];
    }
    region.cause = result_.cause[region.cells.front()];
    region.evidence["ik_seeds_per_cell_min"] = seeds;
    region.evidence["best_position_error_mm"] = 1e3 * closest->position_error;
    region.evidence["best_orientation_error_deg"] = degrees(closest->orientation_error);
    region.evidence["max_tilt_deg"] = degrees(kConeShare * constraints_.task().max_angle);
    region.blocking = closest->reason;
  }

  void explain_not_connected(UnreachableRegion& region) {
    region.kind = "not_connected";
    std::unordered_set<int> inside(region.cells.begin(), region.cells.end());
    const FeasibilityResult& r = result_;
    // The failed link on the region's border to the start's component, else any failed link of the region.
    const Failure* best = nullptr;
    for (const Failure& f : failures_) {
      const bool touches = inside.count(f.a) || inside.count(f.b);
      if (!touches) continue;
      const bool border = r.component[f.a] == 0 || r.component[f.b] == 0;
      if (!best || (border && !(r.component[best->a] == 0 || r.component[best->b] == 0))) best = &f;
    }
    region.cause = ConstraintViolation::None;
    if (!best) {
      region.blocking = "no neighbouring cell of the start's component was ever linked to it";
      return;
    }
    region.evidence["cell_a"] = best->a;
    region.evidence["cell_b"] = best->b;
    region.evidence["joint_move_rad"] = best->check.joint_move;
    region.evidence["max_joint_step_rad"] = options_.max_joint_step;
    std::ostringstream text;
    text << "between cells" << name_cell(grid_, best->a) << " and" << name_cell(grid_, best->b) << ": ";
    if (best->check.joint >= 0) {
      region.evidence["joint"] = best->check.joint;
      text << robot_.joint_names()[best->check.joint] << " would move " << best->check.joint_move << " rad (> "
           << options_.max_joint_step << "): the arm reaches the two cells only in different postures";
    } else {
      region.cause = best->check.violation;
      region.evidence["at_fraction"] = best->check.at;
      text << "the straight joint motion fails the task check (" << to_string(best->check.violation) << ") at "
           << static_cast<int>(100 * best->check.at) << " % of the way";
    }
    region.blocking = text.str();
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
    const bool cut_off = region.status != CellStatus::NoIk;
    text << region.cells.size() << " of " << grid_.size() << " cells "
         << (cut_off ? "cut off (reachable, not connected to the start)" : "unreachable (no IK)") << ": u "
         << format_m(region.uv_min.x()) << "-" << format_m(region.uv_max.x()) << " m, v "
         << format_m(region.uv_min.y()) << "-" << format_m(region.uv_max.y()) << " m, first cell"
         << name_cell(grid_, region.cells.front()) << "; ";
    if (cut_off) {
      text << region.blocking;
    } else {
      text << (region.cause == ConstraintViolation::JointLimits ? "the joint limits forbid the pose there"
               : region.cause == ConstraintViolation::Collision ? "every configuration found there collides"
                                                                : "the part is out of the arm's reach there")
           << " (no IK within " << format_deg(kConeShare * constraints_.task().max_angle, 1) << " of the normal from "
           << static_cast<int>(region.evidence.at("ik_seeds_per_cell_min")) << " or more seeds per cell; closest: "
           << region.blocking << ")";
    }
    region.reason = text.str();
  }

  FeasibilityResult finish_cancelled() {
    label_components();
    for (int cell = 0; cell < grid_.size(); ++cell)
      if (!node_[cell]) result_.status[cell] = CellStatus::Unreached;
    result_.feasible = false;
    result_.reason = "cancelled";
    return std::move(result_);
  }

  struct Failure {
    int a, b;
    LinkCheck check;
  };

  const TaskConstraintEvaluator& constraints_;
  const UvGrid& grid_;
  FeasibilityOptions options_;
  const RobotModel robot_;  // the arm with its position limits kLimitMargin inside
  bool keep_chains_;
  const ProgressCallback& progress_;
  const std::atomic<bool>* cancel_;
  const FeasibilityResult* reference_;  // the G a patch is grown into (nullptr: none)
  Eigen::VectorXd home_;           // the start posture the IK is pulled toward
  Eigen::Isometry3d aim_tool_;     // the aimed point TCP + d * a in the tip frame
  std::vector<std::optional<Eigen::VectorXd>> node_;  // per cell: its configuration
  std::vector<int> set_;           // per cell: its union-find set, -1 without a node
  std::vector<bool> adopted_;      // per cell: its node is the reference's
  std::vector<bool> rolled_;       // per cell: its node (or its last solution) is rolled off a collision
  std::vector<Attempts> attempts_;
  std::vector<Failure> failures_;
  std::unordered_set<std::uint64_t> edges_;
  UnionFind sets_;
  FeasibilityResult result_;
  int reached_ = 0;
  std::string start_failure_;   // why the first start candidate has no node, if it has none
  bool nearest_rescue_;         // a rescued cell keeps its nearest solution, not its first
  bool nearer_posture_ = false;  // a rescue kept its first solution where another lay nearer
  bool look_for_nearer_ = true;  // whether a rescue keeping its first solution looks on to set nearer_posture_
};

}  // namespace

Eigen::VectorXd backed_off(const Eigen::VectorXd& q, const JointLimits& limits, double band, double shift) {
  Eigen::VectorXd out = q;
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    const double middle = 0.5 * (limits.lower[j] + limits.upper[j]);
    if (q[j] < middle && q[j] < limits.lower[j] + band)
      out[j] = std::max(q[j], std::min({q[j] + shift, limits.lower[j] + band, middle}));
    else if (q[j] > limits.upper[j] - band)
      out[j] = std::min(q[j], std::max({q[j] - shift, limits.upper[j] - band, middle}));
  }
  return out;
}

std::vector<int> nearest_reached(const UvGrid& grid, const std::vector<bool>& reached) {
  std::vector<int> nearest(grid.size(), -1);
  std::deque<int> queue;
  for (int i = 0; i < grid.size(); ++i)
    if (reached[i]) {
      nearest[i] = i;
      queue.push_back(i);
    }
  while (!queue.empty()) {
    const int cell = queue.front();
    queue.pop_front();
    for (int n : grid.neighbours(cell, false))
      if (nearest[n] < 0) {
        nearest[n] = nearest[cell];
        queue.push_back(n);
      }
  }
  return nearest;
}

std::string format_m(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f", value);
  return buffer;
}

std::string regions_summary(const FeasibilityResult& r) {
  std::ostringstream text;
  if (r.num_components > 1) text << "the reachable cells form " << r.num_components << " components; ";
  constexpr std::size_t kListed = 3;
  for (std::size_t i = 0; i < std::min(kListed, r.regions.size()); ++i) text << (i ? " | " : "") << r.regions[i].reason;
  if (r.regions.size() > kListed) text << " | and " << r.regions.size() - kListed << " more regions";
  return text.str();
}

std::string name_cell(const UvGrid& grid, int cell) {
  const UvCell& c = grid.cell(cell);
  std::ostringstream text;
  text << " (j " << c.j << ", k " << c.k << ") at (" << format_m(c.point.x()) << ", " << format_m(c.point.y()) << ", "
       << format_m(c.point.z()) << ") m";
  return text.str();
}

std::vector<int> start_candidates(const TaskConstraintEvaluator& constraints, const Eigen::VectorXd& q_start,
                                  int start_cell, int count) {
  if (start_cell >= 0) return {start_cell};
  const UvGrid& grid = constraints.grid();
  const Eigen::Isometry3d tcp = constraints.robot().fk(q_start) * constraints.tool();
  const Eigen::Vector3d aim = tcp.translation() + constraints.task().offset * tcp.linear().col(2);
  std::vector<int> cells(grid.size());
  std::iota(cells.begin(), cells.end(), 0);
  const std::size_t kept = std::min<std::size_t>(count, cells.size());
  std::partial_sort(cells.begin(), cells.begin() + kept, cells.end(), [&](int a, int b) {
    return (grid.cell(a).point - aim).squaredNorm() < (grid.cell(b).point - aim).squaredNorm();
  });
  cells.resize(kept);
  return cells;
}

namespace {

/// Cells in the start's component.
std::size_t connected_cells(const FeasibilityResult& r) {
  return static_cast<std::size_t>(std::count(r.component.begin(), r.component.end(), 0));
}

/// A growth from `cell` in the posture `q` (a patch of `reference` if given), after the first growth: its
/// nearer_posture() is never read.
FeasibilityResult regrow(const Eigen::VectorXd& q, int cell, const FeasibilityResult* reference,
                         const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options, bool keep_chains,
                         const ProgressCallback& progress, const std::atomic<bool>* cancel, bool nearest_rescue) {
  ContinuationRun run(constraints, options, q, keep_chains, progress, cancel, reference, nearest_rescue);
  run.ignore_nearer_posture();
  return run.run(cell);
}

/// One join of what `first` left apart: grown again from each other piece in its posture, and where that
/// leaves cells cut off too, the two postures joined: a patch of `first` grown from the piece, its nodes
/// drifting along the arm's self-motion toward first's nodes until they link to them, then a patch of the
/// piece's G grown from the start. The first feasible G, else the patch with the most cells connected to its
/// start (`first` itself where none has more).
FeasibilityResult join_once(const FeasibilityResult& first, const TaskConstraintEvaluator& constraints,
                            const FeasibilityOptions& options, bool keep_chains, const ProgressCallback& progress,
                            const std::atomic<bool>* cancel, bool nearest_rescue) {
  constexpr std::size_t kRegrowths = 3;
  const std::size_t regrowths = std::min(kRegrowths, first.regions.size());
  auto grow = [&](int from, const FeasibilityResult* reference) {
    return regrow(first.cell_q[from], from, reference, constraints, options, keep_chains, progress, cancel,
                  nearest_rescue);
  };
  std::vector<FeasibilityResult> pieces;
  for (std::size_t i = 0; i < regrowths; ++i) {
    pieces.push_back(grow(first.regions[i].cells.front(), nullptr));
    if (pieces.back().feasible) return std::move(pieces.back());
  }
  FeasibilityResult best = first;
  auto keep_best = [&](FeasibilityResult patched) {
    if (connected_cells(patched) > connected_cells(best)) best = std::move(patched);
  };
  for (std::size_t i = 0; i < regrowths && !(cancel && cancel->load()); ++i) {
    FeasibilityResult patched = grow(first.regions[i].cells.front(), &first);
    if (patched.feasible) return patched;
    keep_best(std::move(patched));
    patched = grow(first.start_cell, &pieces[i]);
    if (patched.feasible) return patched;
    keep_best(std::move(patched));
  }
  return best;
}

/// The first growth (`first_run`, started), then a join of what it left apart (join_once). Where the join's
/// best patch connects more cells but not all, the patch left a piece in a further posture: up to kChained
/// patches follow, each grown from the largest piece the last one left cut off, drifting toward the last
/// one's nodes (cone_segment-irr-noise-upright, random seed 1 case 20: the start's posture held
/// panda_joint6 at its limit over most of the grid and left column 0 in another; the patch grown from
/// column 0 left 6 cells of column 9 in the start's posture, and two more patches joined all 156). An
/// infeasible verdict is the first growth's. `nearest_rescue` as in ContinuationRun, `nearer_posture` (if
/// given) gets the first growth's ContinuationRun::nearer_posture.
FeasibilityResult grow_and_join(ContinuationRun first_run, const TaskConstraintEvaluator& constraints,
                                const FeasibilityOptions& options, bool keep_chains, const ProgressCallback& progress,
                                const std::atomic<bool>* cancel, bool nearest_rescue, bool* nearer_posture) {
  FeasibilityResult first = first_run.finish();
  if (nearer_posture) *nearer_posture = first_run.nearer_posture();
  // Every cell has a configuration but not all in one piece: the growth from the start settled its cells
  // in a posture that another piece cannot join.
  const bool all_reachable = std::none_of(first.regions.begin(), first.regions.end(),
                                          [](const UnreachableRegion& r) { return r.status == CellStatus::NoIk; });
  if (first.feasible || options.verdict_only || !all_reachable || first.start_cell < 0 || (cancel && cancel->load()))
    return first;
  FeasibilityResult joined = join_once(first, constraints, options, keep_chains, progress, cancel, nearest_rescue);
  if (joined.feasible || connected_cells(joined) <= connected_cells(first)) return joined.feasible ? joined : first;
  constexpr int kChained = 3;
  for (int i = 0; i < kChained && !joined.regions.empty() && !(cancel && cancel->load()); ++i) {
    const int from = joined.regions.front().cells.front();
    FeasibilityResult next = regrow(joined.cell_q[from], from, &joined, constraints, options, keep_chains, progress,
                                    cancel, nearest_rescue);
    if (next.feasible) return next;
    joined = std::move(next);
  }
  return first;
}

}  // namespace

FeasibilityResult run_continuation(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
                                   const Eigen::VectorXd& q_start, int start_cell, bool keep_chains,
                                   const ProgressCallback& progress, const std::atomic<bool>* cancel) {
  ContinuationRun started(constraints, options, q_start, keep_chains, progress, cancel);
  started.start(start_cell);
  bool nearer_posture = false;
  FeasibilityResult result =
      grow_and_join(started, constraints, options, keep_chains, progress, cancel, false, &nearer_posture);
  if (result.feasible || !nearer_posture || (cancel && cancel->load())) return result;
  // A rescue left a piece in the first posture its seeds found where another lay nearer its neighbours:
  // all again keeping the nearest (after the first tries, so a case they plan keeps its G). The growth
  // from the start does not depend on the rescue: its copy is finished again.
  started.keep_nearest();
  FeasibilityResult again =
      grow_and_join(std::move(started), constraints, options, keep_chains, progress, cancel, true, nullptr);
  return again.feasible ? again : result;
}

}  // namespace freecover::detail
