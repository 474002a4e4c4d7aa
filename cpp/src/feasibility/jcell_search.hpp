#pragma once
// Private to the feasibility area: the J-cell lattice and Algorithm 2 (CONT) between two uv-cells.

#include "freecover/feasibility/feasibility_checker.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <random>
#include <unordered_set>
#include <vector>

namespace freecover::detail {

/// Chains longer than this many joints are not supported by the lattice keys.
constexpr int kMaxJoints = 16;
constexpr int kNumViolations = 7;  // entries of ConstraintViolation

/// Integer coordinates of a J-cell: q = anchor + step * index (entries past the robot's dof stay 0).
using Lattice = std::array<std::int16_t, kMaxJoints>;
/// One J-cell transition dq / step: each entry -1, 0 or +1.
using Steps = std::array<std::int8_t, kMaxJoints>;

struct LatticeHash {
  std::size_t operator()(const Lattice& x) const {
    std::uint64_t words[4];
    std::memcpy(words, x.data(), sizeof(words));
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (std::uint64_t w : words) {  // splitmix64 finaliser per word
      h ^= w + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
      h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
      h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
      h ^= h >> 31;
    }
    return static_cast<std::size_t>(h);
  }
};

/// How one neighbouring-pair search ended.
enum class PairEnd { Reached, Exhausted, BudgetReached };

struct PairOutcome {
  PairEnd end = PairEnd::Exhausted;
  Lattice reached{};                    ///< the J-cell inside the target cell (Reached only)
  std::vector<Lattice> chain;           ///< source J-cell ... reached, one step apart (keep_chains only)
  std::int64_t evaluated = 0;           ///< J-cells evaluated
  std::array<std::int64_t, kNumViolations> violations{};  ///< rejected J-cells by constraint violated

  /// Adds the J-cells and rejections of an earlier attempt at the same pair.
  void add_work_of(const PairOutcome& earlier) {
    evaluated += earlier.evaluated;
    for (int v = 0; v < kNumViolations; ++v) violations[v] += earlier.violations[v];
  }
};

/// The J-cell lattice anchored at one configuration, and Algorithm 2 on it. Holds scratch buffers:
/// one instance per thread.
class JCellSearch {
 public:
  JCellSearch(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
              const Eigen::VectorXd& anchor, bool keep_chains);

  /// The configuration of J-cell x, rad.
  Eigen::VectorXd configuration(const Lattice& x) const;
  /// Evaluates eq. 16 at J-cell x.
  ConstraintCheck evaluate(const Lattice& x);
  /// The lattice point nearest to q (rad), unchecked; nullopt beyond the lattice's range.
  std::optional<Lattice> nearest(const Eigen::VectorXd& q) const;
  /// A lattice point next to q (one of the 2^n corners of its lattice box, nearest first) that meets
  /// the constraints and maps into `cell`; nullopt if there is none.
  std::optional<Lattice> snap(const Eigen::VectorXd& q, int cell);
  /// Algorithm 2: searches the J-manifold from J-cell `from` (mapping into from_cell) to a J-cell
  /// mapping into the neighbouring to_cell, through J-cells that map into the pair's cells; BudgetReached
  /// once `budget` J-cells were evaluated.
  PairOutcome connect(const Lattice& from, int from_cell, int to_cell, std::int64_t budget);
  /// One damped least-squares step from J-cell x that moves the aimed point TCP + d * a onto to_cell's
  /// centre and turns a onto -b there, keeping the roll about a (the self-motion stays free), rad: a
  /// cheap guess at the IK solution there, good for a neighbouring cell.
  Eigen::VectorXd step_toward(const Lattice& x, int to_cell);
  /// The straight lattice walk from J-cell `from` toward `to` (a J-cell in to_cell), stopping at the
  /// first J-cell inside to_cell; Exhausted as soon as a J-cell fails the constraints or leaves the pair.
  PairOutcome walk(const Lattice& from, const Lattice& to, int from_cell, int to_cell);

 private:
  /// A J-cell on the depth-first path, with its own enumeration of transitions.
  struct Frame {
    Lattice x{};
    double distance = 0.0;  ///< uv distance of its p' to the target cell's centre, m
    Steps base{};           ///< the transition tried first
    std::array<std::int8_t, kMaxJoints> order{};  ///< joints, least to most effect on the aimed point
    bool has_order = false;
    std::int64_t next = 0;  ///< next transition number, 0 = base, up to 3^n - 1
  };

  /// Jacobian of (p_aim, tilt of a about tool x and y) at J-cell x.
  using AimRows = Eigen::Matrix<double, 5, Eigen::Dynamic, 0, 5, kMaxJoints>;

  /// Fills `rows` at J-cell x; returns the TCP pose there.
  Eigen::Isometry3d aim_rows(const Lattice& x, AimRows& rows);
  Frame make_frame(const Lattice& x, double distance, const Steps& incoming, int to_cell);
  /// Fills frame.order (and, for the pseudo-inverse variant, frame.base) from the Jacobian at frame.x.
  void linearise(Frame& frame, int to_cell);
  /// The frame's next untried transition; false when all 3^n - 1 were tried.
  bool next_transition(Frame& frame, Steps& dq) const;
  Steps random_steps();
  bool step(const Lattice& x, const Steps& dq, Lattice& out) const;
  bool allowed(int cell) const;

  const TaskConstraintEvaluator& constraints_;
  const RobotModel& robot_;
  FeasibilityOptions options_;
  Eigen::VectorXd anchor_;
  bool keep_chains_;
  int dof_;
  std::int64_t transitions_;  // 3^n
  std::mt19937_64 rng_;
  // Scratch, reused across calls (no allocation in the hot loop).
  Eigen::VectorXd q_;
  Eigen::Isometry3d tip_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac_;
  std::unordered_set<Lattice, LatticeHash> visited_;
  std::vector<Frame> frames_;
  std::array<int, 4> allowed_cells_{};
  int num_allowed_ = 0;
};

}  // namespace freecover::detail
