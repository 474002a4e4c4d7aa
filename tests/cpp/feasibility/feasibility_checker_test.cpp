#include "feasibility/plate_scene.hpp"

#include <freecover/collision/collision_world.hpp>
#include <freecover/error.hpp>
#include <freecover/robot/ik.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <set>

namespace freecover::test {
namespace {

/// 0.2 m x 0.2 m plate 0.35-0.55 m in front of the base, 0.25 m up: well inside the Panda's reach.
PlateScene inside_scene(double cell = 0.02) { return PlateScene(horizontal(0.35, 0.25), 0.2, 0.2, cell); }

/// A plate from 0.45 m to 1.25 m in front of the base: the Panda reaches only its near part.
PlateScene straddling_scene(double cell) { return PlateScene(horizontal(0.45, 0.25), 0.8, 0.2, cell); }

std::set<std::pair<int, int>> as_set(const std::vector<std::pair<int, int>>& edges) {
  std::set<std::pair<int, int>> out;
  for (auto [a, b] : edges) out.insert({std::min(a, b), std::max(a, b)});
  return out;
}

int count(const FeasibilityResult& r, CellStatus s) {
  return static_cast<int>(std::count(r.status.begin(), r.status.end(), s));
}

TEST(FeasibilityChecker, SurfaceInsideTheWorkspaceIsOneComponent) {
  const PlateScene scene = inside_scene();
  const FeasibilityResult r = scene.run();
  ASSERT_TRUE(r.feasible) << r.reason;
  EXPECT_TRUE(r.reason.empty());
  EXPECT_EQ(r.num_components, 1);
  EXPECT_TRUE(r.regions.empty());
  EXPECT_EQ(count(r, CellStatus::Start), 1);
  EXPECT_EQ(count(r, CellStatus::Connected), scene.grid->size() - 1);
  for (int cell = 0; cell < scene.grid->size(); ++cell) {
    EXPECT_EQ(r.component[cell], 0);
    ASSERT_EQ(r.cell_q[cell].size(), 7);
    // The configuration kept for a cell covers that cell.
    EXPECT_EQ(scene.constraints->check(r.cell_q[cell]).cell, cell);
  }
  // Every pair of 4-neighbours is an edge (a raster may step between any of them).
  std::set<std::pair<int, int>> pairs;
  for (int cell = 0; cell < scene.grid->size(); ++cell)
    for (int n : scene.grid->neighbours(cell)) pairs.insert({std::min(cell, n), std::max(cell, n)});
  EXPECT_EQ(as_set(r.edges), pairs);
  EXPECT_EQ(r.edges.size(), pairs.size());  // each pair once
  EXPECT_GT(r.jcells_visited, r.pairs_checked);
}

TEST(FeasibilityChecker, SurfaceOutOfReachIsInfeasibleEverywhere) {
  const PlateScene scene(horizontal(0.35 + 1.5, 0.25), 0.2, 0.2, 0.02);
  const FeasibilityResult r = scene.run();
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.num_components, 0);
  EXPECT_EQ(count(r, CellStatus::NoIk), scene.grid->size());
  EXPECT_TRUE(r.edges.empty());
  EXPECT_NE(r.reason.find("no IK at the start cell"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("out of the arm's reach"), std::string::npos) << r.reason;
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_EQ(r.regions[0].cells.size(), static_cast<size_t>(scene.grid->size()));
  for (const Eigen::VectorXd& q : r.cell_q) EXPECT_EQ(q.size(), 0);
}

TEST(FeasibilityChecker, SurfaceAcrossTheReachBoundaryNamesTheUnreachableRegion) {
  const PlateScene scene = straddling_scene(0.04);
  const FeasibilityResult r = scene.run();
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.num_components, 1);
  const int connected = count(r, CellStatus::Connected) + count(r, CellStatus::Start);
  const int no_ik = count(r, CellStatus::NoIk);
  EXPECT_GT(connected, scene.grid->size() / 4);
  EXPECT_GT(no_ik, scene.grid->size() / 4);
  ASSERT_FALSE(r.regions.empty());
  const UnreachableRegion& far = r.regions.front();
  EXPECT_EQ(far.status, CellStatus::NoIk);
  EXPECT_NE(r.reason.find("unreachable (no IK): u "), std::string::npos) << r.reason;
  // The unreachable region is the far end of the plate: every cell there lies beyond every connected cell.
  double nearest_unreachable = 1e9, farthest_connected = 0;
  for (int cell = 0; cell < scene.grid->size(); ++cell) {
    const double x = scene.grid->cell(cell).point.x();
    if (r.component[cell] == 0) farthest_connected = std::max(farthest_connected, x);
    if (r.status[cell] == CellStatus::NoIk) nearest_unreachable = std::min(nearest_unreachable, x);
  }
  EXPECT_LT(farthest_connected, nearest_unreachable);
  // The region's uv box contains exactly its cells' centres.
  for (int cell : far.cells) {
    const Eigen::Vector2d uv = scene.grid->cell(cell).uv;
    EXPECT_TRUE((uv.array() > far.uv_min.array()).all() && (uv.array() < far.uv_max.array()).all());
  }
}

TEST(FeasibilityChecker, EveryLatticeEdgeIsBackedByAChainOfConstrainedOneStepMoves) {
  const PlateScene scene = straddling_scene(0.04);
  FeasibilityOptions options;
  options.variant = SearchVariant::IkWalk;
  const FeasibilityResult r = scene.run(options, /*keep_chains=*/true);
  ASSERT_EQ(r.edge_chains.size(), r.edges.size());
  ASSERT_FALSE(r.edges.empty());
  const double d = scene.task.offset;
  for (size_t e = 0; e < r.edges.size(); ++e) {
    const auto [from, to] = r.edges[e];
    const std::vector<Eigen::VectorXd>& chain = r.edge_chains[e];
    ASSERT_GE(chain.size(), 2u);
    EXPECT_LT((chain.front() - r.cell_q[from]).norm(), 1e-12) << "edge " << e;
    for (size_t i = 0; i < chain.size(); ++i) {
      const Eigen::VectorXd& q = chain[i];
      ASSERT_TRUE(scene.robot.within_limits(q));
      if (i > 0) {
        const Eigen::ArrayXd steps = (q - chain[i - 1]).array() / options.step;
        EXPECT_LT((steps - steps.round()).abs().maxCoeff(), 1e-9);
        EXPECT_NEAR(steps.abs().maxCoeff(), 1.0, 1e-9) << "edge " << e << " step " << i;
      }
      // Re-run FK and the ray cast independently of the evaluator.
      const Eigen::Isometry3d tcp = scene.robot.fk(q) * scene.tool;
      const Eigen::Vector3d a = tcp.linear().col(2);
      const auto hit = scene.mesh->first_hit(tcp.translation(), a);
      ASSERT_TRUE(hit.has_value()) << "edge " << e << " step " << i;
      EXPECT_LE(std::abs(hit->distance - d), r.offset_tolerance + 1e-12);
      EXPECT_LE(std::acos(std::min(1.0, -scene.mesh->face_normal(hit->face).dot(a))), scene.task.max_angle + 1e-12);
      const int cell = scene.grid->cell_at(scene.grid->uv_of(hit->face, hit->barycentric));
      if (i == 0) EXPECT_EQ(cell, from);
      if (i + 1 == chain.size()) EXPECT_EQ(cell, to);
      // Between the ends p' stays in the pair, or (the ik_walk variant's straight walk may clip a
      // corner) in a cell touching both cells of the pair.
      const UvCell& c = scene.grid->cell(cell);
      const UvCell& cf = scene.grid->cell(from);
      const UvCell& ct = scene.grid->cell(to);
      auto touches = [&](const UvCell& o) { return std::max(std::abs(c.j - o.j), std::abs(c.k - o.k)) <= 1; };
      if (i > 0 && i + 1 < chain.size()) EXPECT_TRUE(touches(cf) && touches(ct)) << "edge " << e;
    }
  }
}

/// Independent reachability, by the constraints' definition: some point p' of the cell seen at distance d
/// along an approach vector a within alpha of -b (the TCP at p' - d a), by IK from two seeds.
bool reachable_by_ik(const PlateScene& scene, int cell, std::mt19937_64& rng) {
  const UvCell& c = scene.grid->cell(cell);
  IkOptions options;
  options.tool = scene.tool;
  options.mode = IkMode::FreeToolZ;
  std::normal_distribution<double> noise(0.0, 0.4);
  const double edge = 0.45;  // points near the cell edges: p' anywhere in the cell counts
  const double tilt = 0.95 * scene.task.max_angle;
  const Eigen::Matrix3d down = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z onto -b
  for (const Eigen::Vector2d& shift : {Eigen::Vector2d(0, 0), Eigen::Vector2d(edge, 0), Eigen::Vector2d(-edge, 0),
                                       Eigen::Vector2d(0, edge), Eigen::Vector2d(0, -edge)}) {
    const auto point = scene.grid->surface_at(c.uv + shift.cwiseProduct(Eigen::Vector2d(scene.grid->du(), scene.grid->dv())));
    if (!point) continue;
    for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                        Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1)}) {
      Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
      target.linear() = (axis.z() > 0 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(tilt, axis).toRotationMatrix()) * down;
      target.translation() = point->point - scene.task.offset * target.linear().col(2);
      for (int attempt = 0; attempt < 2; ++attempt) {
        Eigen::VectorXd seed = ready_configuration();
        if (attempt > 0)
          for (int i = 0; i < 7; ++i) seed[i] += noise(rng);
        seed = seed.cwiseMax(scene.robot.limits().lower).cwiseMin(scene.robot.limits().upper);
        if (solve_ik(scene.robot, target, seed, options).success) return true;
      }
    }
  }
  return false;
}

TEST(FeasibilityChecker, ReachableCellsAgreeWithIndependentIkSampling) {
  const PlateScene scene = straddling_scene(0.04);
  const FeasibilityResult r = scene.run();
  std::mt19937_64 rng(3);
  int agree = 0;
  for (int cell = 0; cell < scene.grid->size(); ++cell) {
    const bool in_g = r.component[cell] == 0;
    const bool by_ik = reachable_by_ik(scene, cell, rng);
    EXPECT_EQ(in_g, by_ik) << "cell " << cell << " at x = " << scene.grid->cell(cell).point.x();
    agree += in_g == by_ik;
  }
  EXPECT_EQ(agree, scene.grid->size());
}

TEST(FeasibilityChecker, FasterVariantsAgreeWithThePaper) {
  FeasibilityOptions paper, fast, walk;
  paper.variant = SearchVariant::Paper;
  fast.variant = SearchVariant::PseudoInverse;
  walk.variant = SearchVariant::IkWalk;
  for (const PlateScene& scene : {inside_scene(), straddling_scene(0.04)}) {
    const FeasibilityResult a = scene.run(paper);
    for (const FeasibilityOptions& other : {fast, walk}) {
      const FeasibilityResult b = scene.run(other);
      EXPECT_EQ(a.feasible, b.feasible) << to_string(other.variant);
      EXPECT_EQ(a.component, b.component) << to_string(other.variant);
    }
  }
  // Where every pair connects, steering toward the neighbour needs fewer J-cells than random directions.
  const PlateScene scene = inside_scene();
  EXPECT_LT(scene.run(fast).jcells_visited, scene.run(paper).jcells_visited / 2);
}

TEST(FeasibilityChecker, SameSeedSameResult) {
  const PlateScene scene = inside_scene();
  FeasibilityOptions options;
  options.seed = 42;
  const FeasibilityResult a = scene.run(options);
  const FeasibilityResult b = scene.run(options);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.jcells_visited, b.jcells_visited);
  for (size_t i = 0; i < a.cell_q.size(); ++i) EXPECT_EQ(a.cell_q[i], b.cell_q[i]);
}

TEST(FeasibilityChecker, TinyBudgetIsReportedApartFromExhaustion) {
  const PlateScene scene = inside_scene();
  FeasibilityOptions options;
  options.variant = SearchVariant::Paper;  // the budget bounds the depth-first search
  options.max_jcells_per_pair = 2;
  const FeasibilityResult r = scene.run(options);
  EXPECT_FALSE(r.feasible);
  EXPECT_GT(r.pairs_budget_reached, 0);
  EXPECT_GT(count(r, CellStatus::BudgetReached), 0);
  EXPECT_EQ(count(r, CellStatus::NoIk), 0);  // IK reaches every cell: the budget is to blame
  EXPECT_NE(r.reason.find("max_jcells_per_pair"), std::string::npos) << r.reason;
}

TEST(FeasibilityChecker, EdgeBudgetChangesOnlyTheEdges) {
  // A pair into a cell that already has a configuration cannot reach a new cell: cutting its budget
  // may drop edges but must leave the cells, their configurations and the components as they were.
  const PlateScene scene = straddling_scene(0.04);
  FeasibilityOptions full, cut;
  full.variant = cut.variant = SearchVariant::IkWalk;
  full.max_jcells_per_edge = full.max_jcells_per_pair;
  cut.max_jcells_per_edge = 1;  // the search stops after its first J-cell
  const FeasibilityResult a = scene.run(full);
  const FeasibilityResult b = scene.run(cut);
  EXPECT_EQ(a.feasible, b.feasible);
  EXPECT_EQ(a.component, b.component);
  EXPECT_EQ(a.status, b.status);
  for (size_t i = 0; i < a.cell_q.size(); ++i) EXPECT_EQ(a.cell_q[i], b.cell_q[i]) << "cell " << i;
  const std::set<std::pair<int, int>> kept = as_set(b.edges), all = as_set(a.edges);
  EXPECT_TRUE(std::includes(all.begin(), all.end(), kept.begin(), kept.end()));
  EXPECT_LT(b.jcells_visited, a.jcells_visited);  // some searches between reached cells were cut
  // The paper's variant ignores the edge budget.
  full.variant = cut.variant = SearchVariant::Paper;
  EXPECT_EQ(as_set(scene.run(full).edges), as_set(scene.run(cut).edges));
}

TEST(FeasibilityChecker, IkWalkLinksReachedNeighboursByStraightWalks) {
  // With almost no budget for the search between reached cells, the straight lattice walks alone
  // still link every pair of 4-neighbours on a plate well inside the workspace.
  const PlateScene scene = inside_scene();
  FeasibilityOptions options;
  options.variant = SearchVariant::IkWalk;
  options.max_jcells_per_edge = 1;
  const FeasibilityResult r = scene.run(options);
  ASSERT_TRUE(r.feasible) << r.reason;
  std::set<std::pair<int, int>> pairs;
  for (int cell = 0; cell < scene.grid->size(); ++cell)
    for (int n : scene.grid->neighbours(cell)) pairs.insert({std::min(cell, n), std::max(cell, n)});
  EXPECT_EQ(as_set(r.edges), pairs);
  EXPECT_EQ(r.pairs_budget_reached, 0);
}

TEST(FeasibilityChecker, RecordsEveryPairCheck) {
  for (SearchVariant variant : {SearchVariant::IkWalk, SearchVariant::Continuation}) {
    FeasibilityOptions options;
    options.variant = variant;
    const FeasibilityResult r = straddling_scene(0.04).run(options);
    ASSERT_GT(r.pairs_checked, 0);
    ASSERT_EQ(r.pair_jcells.size(), static_cast<size_t>(r.pairs_checked));
    ASSERT_EQ(r.pair_us.size(), static_cast<size_t>(r.pairs_checked));
    std::int64_t total = 0;
    // A lattice search evaluates its first J-cell at least; a continuation link only the points between
    // two nodes (none when no joint moves a whole step).
    const std::int32_t least = variant == SearchVariant::IkWalk ? 1 : 0;
    for (std::int32_t n : r.pair_jcells) {
      EXPECT_GE(n, least);
      total += n;
    }
    EXPECT_EQ(total, r.jcells_visited);
    EXPECT_TRUE(std::all_of(r.pair_us.begin(), r.pair_us.end(), [](float us) { return us >= 0; }));
  }
}

/// Independent check of one configuration against the task: FK, the ray along a onto the mesh, the
/// offset band and alpha at the face it hits; returns the cell hit (-1 when the check fails).
int cell_meeting_the_task(const PlateScene& scene, const Eigen::VectorXd& q, double offset_tolerance) {
  if (!scene.robot.within_limits(q)) return -1;
  const Eigen::Isometry3d tcp = scene.robot.fk(q) * scene.tool;
  const Eigen::Vector3d a = tcp.linear().col(2);
  const auto hit = scene.mesh->first_hit(tcp.translation(), a);
  if (!hit || std::abs(hit->distance - scene.task.offset) > offset_tolerance + 1e-12) return -1;
  if (std::acos(std::min(1.0, -scene.mesh->face_normal(hit->face).dot(a))) > scene.task.max_angle + 1e-12) return -1;
  return scene.grid->cell_at(scene.grid->uv_of(hit->face, hit->barycentric));
}

TEST(FeasibilityChecker, ContinuationEdgesComposeAtTheNodes) {
  // The guarantee Stage D builds on: an edge runs from one cell's configuration to the other's
  // (not to some configuration over the cell), straight in joint space, within the joint step bound,
  // and every point on it one joint step apart meets the task. So any walk on G is a joint path.
  const PlateScene scene = straddling_scene(0.04);
  FeasibilityOptions options;
  ASSERT_EQ(options.variant, SearchVariant::Continuation);  // the default
  const FeasibilityResult r = scene.run(options, /*keep_chains=*/true);
  ASSERT_EQ(r.edge_chains.size(), r.edges.size());
  ASSERT_FALSE(r.edges.empty());
  for (size_t e = 0; e < r.edges.size(); ++e) {
    const auto [from, to] = r.edges[e];
    const std::vector<Eigen::VectorXd>& chain = r.edge_chains[e];
    ASSERT_GE(chain.size(), 2u);
    EXPECT_LT((chain.front() - r.cell_q[from]).norm(), 1e-12) << "edge " << e;
    EXPECT_LT((chain.back() - r.cell_q[to]).norm(), 1e-12) << "edge " << e;
    EXPECT_LE((r.cell_q[to] - r.cell_q[from]).cwiseAbs().maxCoeff(), options.max_joint_step) << "edge " << e;
    for (size_t i = 0; i < chain.size(); ++i) {
      if (i > 0) EXPECT_LE((chain[i] - chain[i - 1]).cwiseAbs().maxCoeff(), options.step + 1e-12);
      EXPECT_GE(cell_meeting_the_task(scene, chain[i], r.offset_tolerance), 0) << "edge " << e << " point " << i;
    }
    EXPECT_EQ(cell_meeting_the_task(scene, chain.front(), r.offset_tolerance), from);
    EXPECT_EQ(cell_meeting_the_task(scene, chain.back(), r.offset_tolerance), to);
  }
}

TEST(FeasibilityChecker, ContinuationClassifiesWhatItCannotReach) {
  const PlateScene scene = straddling_scene(0.04);
  const FeasibilityResult r = scene.run();
  ASSERT_FALSE(r.feasible);
  ASSERT_FALSE(r.regions.empty());
  for (const UnreachableRegion& region : r.regions) {
    ASSERT_EQ(region.kind, "no_configuration_within_alpha") << region.reason;
    EXPECT_EQ(region.status, CellStatus::NoIk);
    // Evidence: IK from many diverse seeds at every cell, and how close the best came.
    EXPECT_GE(region.evidence.at("ik_seeds_per_cell_min"), 10);
    EXPECT_GT(region.evidence.at("best_position_error_mm"), 1.0);
    EXPECT_FALSE(region.blocking.empty());
    EXPECT_NE(region.reason.find("(j "), std::string::npos) << region.reason;
  }
}

// Where the first posture hits a post, Stage B rolls the wrist by the least that clears, to within half a
// joint step (it rolls in steps within max_joint_step, so the nodes beside stay linkable): the same TCP pose
// with the wrist rolled less, either way, fails Stage B's own check.
TEST(FeasibilityChecker, ContinuationRollsTheWristByTheLeastThatClearsAPost) {
  PlateScene scene(horizontal(0.40, 0.10), 0.16, 0.12, 0.02);
  const RobotModel& robot = scene.robot;
  const FeasibilityResult plain = scene.run();
  ASSERT_TRUE(plain.feasible) << plain.reason;
  const size_t cell = static_cast<size_t>(plain.start_cell);
  const Eigen::VectorXd first = plain.cell_q[cell];
  const CollisionBody housing = builtin_collision_bodies(robot).back().second;  // a copy: the vector is a temporary
  const Eigen::Vector3d post = robot.joint_frames(first)[6] * housing.pose * Eigen::Vector3d(0, 0, 0.045);
  CollisionOptions o;
  o.obstacles.push_back({"post", CollisionShape::make_box(Eigen::Vector3d::Constant(0.02)), Eigen::Isometry3d::Identity()});
  o.obstacles.back().pose.translation() = post;
  const CollisionWorld world(robot, scene.mesh->vertices(), scene.mesh->faces(), o);
  scene.constraints->set_collision_world(&world);
  ASSERT_EQ(scene.constraints->check(first).violation, ConstraintViolation::Collision);
  const FeasibilityResult r = scene.run();
  ASSERT_TRUE(r.feasible) << r.reason;
  ASSERT_EQ(static_cast<size_t>(r.start_cell), cell);
  const double roll = std::abs(r.cell_q[cell][6] - first[6]);
  ASSERT_GT(roll, 0.2) << "the node over the post's cell is rolled";
  IkOptions ik;
  ik.tool = scene.tool;
  ik.mode = IkMode::FreeToolZ;
  const Eigen::Isometry3d tcp = robot.fk(r.cell_q[cell]) * scene.tool;
  const double less = roll - 0.5 * FeasibilityOptions().max_joint_step;
  int tried = 0;
  for (double s = -less; s <= less; s += 0.05) {
    Eigen::VectorXd seed = first;
    seed[6] += s;
    ik.posture = seed;
    const IkResult q = solve_ik(robot, tcp, seed, ik);
    if (!q.success || std::abs(q.q[6] - seed[6]) > 0.05) continue;  // not this roll
    ++tried;
    EXPECT_FALSE(scene.constraints->check(q.q).ok()) << "rolled by " << s << " rad, the node by " << roll;
  }
  EXPECT_GT(tried, 0);
}

TEST(FeasibilityChecker, EightNeighboursAddsDiagonalEdges) {
  const PlateScene scene = inside_scene(0.04);
  FeasibilityOptions options;
  options.eight_neighbours = true;
  const FeasibilityResult r = scene.run(options);
  ASSERT_TRUE(r.feasible) << r.reason;
  int diagonal = 0;
  for (auto [a, b] : r.edges)
    diagonal += scene.grid->cell(a).j != scene.grid->cell(b).j && scene.grid->cell(a).k != scene.grid->cell(b).k;
  EXPECT_GT(diagonal, 0);
}

TEST(FeasibilityChecker, ReportsProgressAndHonoursCancel) {
  const PlateScene scene = inside_scene(0.01);
  const FeasibilityChecker checker(*scene.constraints, scene.robot, {});
  std::vector<double> fractions;
  const FeasibilityResult done = checker.run(ready_configuration(), -1, false, [&](const std::string& stage, double f) {
    EXPECT_EQ(stage, "feasibility");
    fractions.push_back(f);
  });
  ASSERT_TRUE(done.feasible) << done.reason;
  ASSERT_GE(fractions.size(), 2u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);

  std::atomic<bool> cancel{false};
  const FeasibilityResult stopped = checker.run(ready_configuration(), -1, false,
                                                [&](const std::string&, double) { cancel = true; }, &cancel);
  EXPECT_FALSE(stopped.feasible);
  EXPECT_EQ(stopped.reason, "cancelled");
  EXPECT_GT(count(stopped, CellStatus::Unreached), 0);
}

TEST(FeasibilityChecker, RejectsBadArguments) {
  const PlateScene scene = inside_scene();
  FeasibilityOptions options;
  options.step = 0;
  EXPECT_THROW(FeasibilityChecker(*scene.constraints, scene.robot, options), InvalidInputError);
  options.step = 2 * kDefaultJointStep;  // the evaluator derived its band from the default step
  EXPECT_THROW(FeasibilityChecker(*scene.constraints, scene.robot, options), InvalidInputError);
  options = FeasibilityOptions{};
  options.max_jcells_per_edge = 0;
  EXPECT_THROW(FeasibilityChecker(*scene.constraints, scene.robot, options), InvalidInputError);
  const FeasibilityChecker checker(*scene.constraints, scene.robot, {});
  EXPECT_THROW(checker.run(Eigen::VectorXd::Zero(6)), InvalidInputError);
  EXPECT_THROW(checker.run(ready_configuration(), scene.grid->size()), InvalidInputError);
}

}  // namespace
}  // namespace freecover::test
