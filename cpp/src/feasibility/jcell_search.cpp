#include "feasibility/jcell_search.hpp"

#include "freecover/error.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace freecover::detail {

namespace {

constexpr int kLatticeLimit = std::numeric_limits<std::int16_t>::max();

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

/// A joint-space vector with no heap allocation (the search's hot loop).
using JointMove = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;

/// The damped least-squares joint move rows^+ error (rad) for task rows of any height.
template <int Rows>
JointMove damped_least_squares(const Eigen::Matrix<double, Rows, Eigen::Dynamic, 0, Rows, kMaxJoints>& rows,
                               const Eigen::Matrix<double, Rows, 1>& error) {
  constexpr double kDamping = 1e-3;
  const Eigen::Matrix<double, Rows, Rows> gram =
      rows * rows.transpose() + kDamping * kDamping * Eigen::Matrix<double, Rows, Rows>::Identity();
  return rows.transpose() * gram.ldlt().solve(error);
}

/// The value of a joint's step after `turns` changes: cycles -1 -> 0 -> +1 -> -1 starting from v.
std::int8_t cycled(std::int8_t v, int turns) { return static_cast<std::int8_t>((v + 1 + turns) % 3 - 1); }

bool is_zero(const Steps& dq) {
  return std::all_of(dq.begin(), dq.end(), [](std::int8_t s) { return s == 0; });
}

/// The cells a chain between two neighbours may pass: both, and for a diagonal pair the two cells
/// beside both (the straight line between diagonal centres runs through their common corner).
int pair_cells(const UvGrid& grid, int from, int to, std::array<int, 4>& out) {
  int count = 0;
  out[count++] = from;
  out[count++] = to;
  const UvCell& a = grid.cell(from);
  const UvCell& b = grid.cell(to);
  if (a.j != b.j && a.k != b.k) {
    for (int side : {grid.index(a.j, b.k), grid.index(b.j, a.k)})
      if (side >= 0) out[count++] = side;
  }
  return count;
}

}  // namespace

JCellSearch::JCellSearch(const TaskConstraintEvaluator& constraints, const FeasibilityOptions& options,
                         const Eigen::VectorXd& anchor, bool keep_chains)
    : constraints_(constraints), robot_(constraints.robot()), options_(options), anchor_(anchor),
      keep_chains_(keep_chains), dof_(static_cast<int>(anchor.size())), rng_(options.seed),
      q_(anchor), jac_(6, anchor.size()) {
  if (dof_ < 1 || dof_ > kMaxJoints)
    throw InvalidInputError("the feasibility search supports 1 to " + std::to_string(kMaxJoints) +
                            " joints, the robot has " + std::to_string(dof_));
  transitions_ = 1;
  for (int i = 0; i < dof_; ++i) transitions_ *= 3;
  visited_.reserve(static_cast<std::size_t>(std::min<std::int64_t>(options.max_jcells_per_pair, 1 << 16)) * 2);
}

Eigen::VectorXd JCellSearch::configuration(const Lattice& x) const {
  Eigen::VectorXd q(dof_);
  for (int i = 0; i < dof_; ++i) q[i] = anchor_[i] + options_.step * x[i];
  return q;
}

ConstraintCheck JCellSearch::evaluate(const Lattice& x) {
  for (int i = 0; i < dof_; ++i) q_[i] = anchor_[i] + options_.step * x[i];
  return constraints_.check(q_);
}

std::optional<Lattice> JCellSearch::nearest(const Eigen::VectorXd& q) const {
  Lattice x{};
  for (int i = 0; i < dof_; ++i) {
    const double t = (q[i] - anchor_[i]) / options_.step;
    if (!(std::abs(t) < kLatticeLimit - 1)) return std::nullopt;
    x[i] = static_cast<std::int16_t>(std::lround(t));
  }
  return x;
}

std::optional<Lattice> JCellSearch::snap(const Eigen::VectorXd& q, int cell) {
  Lattice lower{};
  std::array<double, kMaxJoints> fraction{};
  std::uint32_t rounded = 0;  // the nearest corner, tried first: it mostly succeeds, and sorting costs more
  for (int i = 0; i < dof_; ++i) {
    const double t = (q[i] - anchor_[i]) / options_.step;
    if (!(std::abs(t) < kLatticeLimit - 1)) return std::nullopt;
    lower[i] = static_cast<std::int16_t>(std::floor(t));
    fraction[i] = t - lower[i];
    if (fraction[i] > 0.5) rounded |= 1u << i;
  }
  auto corner = [&](std::uint32_t mask) {
    Lattice x = lower;
    for (int i = 0; i < dof_; ++i) x[i] = static_cast<std::int16_t>(x[i] + (mask >> i & 1u));
    return x;
  };
  auto fits = [&](const Lattice& x) {
    const ConstraintCheck c = evaluate(x);
    return c.ok() && c.cell == cell;
  };
  if (fits(corner(rounded))) return corner(rounded);
  // Corner `mask` rounds joint i up when bit i is set; visit the others by distance from q.
  std::vector<std::uint32_t> corners(std::size_t{1} << dof_);
  std::vector<double> distance(corners.size(), 0.0);
  std::iota(corners.begin(), corners.end(), 0u);
  for (std::uint32_t mask : corners)
    for (int i = 0; i < dof_; ++i) {
      const double d = (mask >> i & 1u) ? 1.0 - fraction[i] : fraction[i];
      distance[mask] += d * d;
    }
  std::stable_sort(corners.begin(), corners.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return distance[a] < distance[b]; });
  for (std::uint32_t mask : corners)
    if (mask != rounded && fits(corner(mask))) return corner(mask);
  return std::nullopt;
}

bool JCellSearch::step(const Lattice& x, const Steps& dq, Lattice& out) const {
  for (int i = 0; i < dof_; ++i) {
    const int v = x[i] + dq[i];
    if (v > kLatticeLimit || v < -kLatticeLimit) return false;  // only reachable for unbounded joints
    out[i] = static_cast<std::int16_t>(v);
  }
  return true;
}

bool JCellSearch::allowed(int cell) const {
  for (int i = 0; i < num_allowed_; ++i)
    if (allowed_cells_[i] == cell) return true;
  return false;
}

Steps JCellSearch::random_steps() {
  Steps dq{};
  while (is_zero(dq))
    for (int i = 0; i < dof_; ++i) dq[i] = static_cast<std::int8_t>(static_cast<int>(rng_() % 3) - 1);
  return dq;
}

Eigen::Isometry3d JCellSearch::aim_rows(const Lattice& x, AimRows& rows) {
  for (int i = 0; i < dof_; ++i) q_[i] = anchor_[i] + options_.step * x[i];
  robot_.fk_and_jacobian(q_, tip_, jac_);
  const Eigen::Isometry3d tcp = tip_ * constraints_.tool();
  const double d = constraints_.task().offset;
  // The aimed point p_aim = TCP + d * a is where p' lies when the offset holds; its Jacobian tells how
  // far each joint moves the point the tool covers.
  const Eigen::Vector3d aim = tcp.translation() + d * tcp.linear().col(2);
  rows.resize(5, dof_);
  rows.topRows<3>() = jac_.topRows<3>() - skew(aim - tip_.translation()) * jac_.bottomRows<3>();
  rows.row(3) = tcp.linear().col(0).transpose() * jac_.bottomRows<3>();  // tilt of a about tool x
  rows.row(4) = tcp.linear().col(1).transpose() * jac_.bottomRows<3>();  // tilt of a about tool y
  return tcp;
}

Eigen::VectorXd JCellSearch::step_toward(const Lattice& x, int to_cell) {
  AimRows rows;
  const Eigen::Isometry3d tcp = aim_rows(x, rows);
  const UvCell& target = constraints_.grid().cell(to_cell);
  const Eigen::Vector3d a = tcp.linear().col(2);
  // Rows: the aimed point and the whole tool rotation. The error turns a onto -b by the least rotation
  // and leaves the roll about a where it is, as the IK's target does: a free roll would drift from pair
  // to pair, and Stage D starts from these configurations.
  Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxJoints> pose(6, dof_);
  pose.topRows<3>() = rows.topRows<3>();
  pose.bottomRows<3>() = jac_.bottomRows<3>();
  Eigen::Matrix<double, 6, 1> error;
  error.head<3>() = target.point - (tcp.translation() + constraints_.task().offset * a);
  error.tail<3>() = a.cross(-target.normal);
  return configuration(x) + damped_least_squares<6>(pose, error);
}

void JCellSearch::linearise(Frame& frame, int to_cell) {
  AimRows rows;
  const Eigen::Isometry3d tcp = aim_rows(frame.x, rows);
  const Eigen::Vector3d aim = tcp.translation() + constraints_.task().offset * tcp.linear().col(2);

  std::array<double, kMaxJoints> effect{};
  for (int i = 0; i < dof_; ++i) effect[i] = rows.block(0, i, 3, 1).norm();
  std::array<int, kMaxJoints> order{};
  std::iota(order.begin(), order.begin() + dof_, 0);
  std::stable_sort(order.begin(), order.begin() + dof_, [&](int a, int b) { return effect[a] < effect[b]; });
  for (int i = 0; i < dof_; ++i) frame.order[i] = static_cast<std::int8_t>(order[i]);
  frame.has_order = true;
  if (options_.variant == SearchVariant::Paper) return;

  // Damped least squares: move p_aim to the target centre (which also restores the offset) without
  // tilting a; rotation about a and the self-motion are left free. Only the direction matters.
  Eigen::Matrix<double, 5, 1> error = Eigen::Matrix<double, 5, 1>::Zero();
  error.head<3>() = constraints_.grid().cell(to_cell).point - aim;
  const JointMove v = damped_least_squares<5>(rows, error);  // joint velocities
  const double largest = v.cwiseAbs().maxCoeff();
  frame.base = Steps{};
  for (int i = 0; i < dof_; ++i)
    if (largest > 0 && std::abs(v[i]) >= 0.5 * largest) frame.base[i] = static_cast<std::int8_t>(v[i] > 0 ? 1 : -1);
  if (is_zero(frame.base)) frame.base[order[dof_ - 1]] = 1;
}

JCellSearch::Frame JCellSearch::make_frame(const Lattice& x, double distance, const Steps& incoming, int to_cell) {
  Frame frame;
  frame.x = x;
  frame.distance = distance;
  frame.base = incoming;
  if (options_.variant != SearchVariant::Paper) linearise(frame, to_cell);
  return frame;
}

bool JCellSearch::next_transition(Frame& frame, Steps& dq) const {
  // Transition m, written in base 3 over the joints from least to most significant, says how many
  // times each joint's step is changed from the base: the least significant joints change first
  // (the paper's adjustment), and every one of the 3^n - 1 neighbours comes up exactly once.
  while (frame.next < transitions_) {
    std::int64_t m = frame.next++;
    dq = frame.base;
    for (int i = 0; m > 0; ++i, m /= 3) {
      const int joint = frame.order[i];
      dq[joint] = cycled(frame.base[joint], static_cast<int>(m % 3));
    }
    if (!is_zero(dq)) return true;
  }
  return false;
}

PairOutcome JCellSearch::connect(const Lattice& from, int from_cell, int to_cell, std::int64_t budget) {
  PairOutcome out;
  const UvGrid& grid = constraints_.grid();
  const Eigen::Vector2d target = grid.cell(to_cell).uv;
  num_allowed_ = pair_cells(grid, from_cell, to_cell, allowed_cells_);
  visited_.clear();
  frames_.clear();

  const ConstraintCheck origin = evaluate(from);
  out.evaluated = 1;
  if (!origin.ok()) throw InvalidInputError("feasibility search started from a J-cell that fails the constraints");
  visited_.insert(from);
  const Steps first = options_.variant == SearchVariant::Paper ? random_steps() : Steps{};
  frames_.push_back(make_frame(from, (origin.uv - target).norm(), first, to_cell));

  Steps dq{};
  Lattice next{};
  while (!frames_.empty()) {
    Frame& top = frames_.back();
    if (top.next == 1 && !top.has_order) linearise(top, to_cell);  // the base failed: order the adjustments
    if (!next_transition(top, dq)) {
      frames_.pop_back();
      continue;
    }
    if (!step(top.x, dq, next) || !visited_.insert(next).second) continue;
    if (out.evaluated >= budget) {
      out.end = PairEnd::BudgetReached;
      return out;
    }
    ++out.evaluated;
    const ConstraintCheck c = evaluate(next);
    if (!c.ok()) {
      ++out.violations[static_cast<int>(c.violation)];
      continue;
    }
    const double distance = (c.uv - target).norm();
    // Moves must cover only the pair's cells and approach the target centre: this is the paper's
    // "direction from uv to a neighbour uv_N", and keeps the depth-first search from wandering in
    // the (roll, self-motion) directions that do not move p'.
    if (!allowed(c.cell) || !(distance < top.distance)) continue;
    if (c.cell == to_cell) {
      out.end = PairEnd::Reached;
      out.reached = next;
      if (keep_chains_) {
        for (const Frame& f : frames_) out.chain.push_back(f.x);
        out.chain.push_back(next);
      }
      return out;
    }
    Frame child = make_frame(next, distance, dq, to_cell);  // keep moving in the same direction
    frames_.push_back(child);
  }
  out.end = PairEnd::Exhausted;
  return out;
}

PairOutcome JCellSearch::walk(const Lattice& from, const Lattice& to, int from_cell, int to_cell) {
  PairOutcome out;
  const UvGrid& grid = constraints_.grid();
  const UvCell& a = grid.cell(from_cell);
  const UvCell& b = grid.cell(to_cell);
  // p' may pass the cells beside both ends (the line from an off-centre p' in from_cell to the
  // neighbour's centre can clip a corner): those touch both cells, so the pair stays continuous.
  auto beside_both = [&](int cell) {
    const UvCell& c = grid.cell(cell);
    return std::max(std::abs(c.j - a.j), std::abs(c.k - a.k)) <= 1 && std::max(std::abs(c.j - b.j), std::abs(c.k - b.k)) <= 1;
  };
  int length = 0;
  for (int i = 0; i < dof_; ++i) length = std::max(length, std::abs(to[i] - from[i]));
  if (keep_chains_) out.chain.push_back(from);
  // The straight line from `from` to `to`, rounded to the lattice: |delta_i| / length <= 1, so each
  // step moves every joint by at most one lattice step.
  Lattice x = from;
  for (int s = 1; s <= length; ++s) {
    for (int i = 0; i < dof_; ++i)
      x[i] = static_cast<std::int16_t>(from[i] + std::lround(static_cast<double>(to[i] - from[i]) * s / length));
    ++out.evaluated;
    const ConstraintCheck c = evaluate(x);
    if (!c.ok() || !beside_both(c.cell)) {
      if (!c.ok()) ++out.violations[static_cast<int>(c.violation)];
      out.chain.clear();
      return out;  // Exhausted: the caller falls back to the depth-first search
    }
    if (keep_chains_) out.chain.push_back(x);
    if (c.cell == to_cell) {
      out.end = PairEnd::Reached;
      out.reached = x;
      return out;
    }
  }
  out.chain.clear();
  return out;
}

}  // namespace freecover::detail
