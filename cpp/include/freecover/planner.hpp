#pragma once
/// The whole pipeline: uv grid -> feasibility -> pattern -> path -> timed trajectory.
/// The one object a cell controller or the Python driver needs.

#include <freecover/collision/collision_world.hpp>
#include <freecover/coat/coat_simulator.hpp>
#include <freecover/error.hpp>
#include <freecover/feasibility/feasibility_checker.hpp>
#include <freecover/geometry/mesh.hpp>
#include <freecover/path/metrics.hpp>
#include <freecover/path/overshoot.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/robot/robot_model.hpp>
#include <freecover/surface/uv_grid.hpp>
#include <freecover/surface/uv_map.hpp>

#include <atomic>
#include <map>
#include <string>
#include <vector>

namespace freecover {

/// Which side of the mesh the tool works on.
enum class ToolSide {
  Auto,     ///< one side for the whole part: the one facing the TCP of the start configuration (area-weighted)
  Normals,  ///< the side the mesh's winding normals point to
  Flip,     ///< the other side
};
ToolSide tool_side_from_string(const std::string& name);
const char* to_string(ToolSide side);

/// Everything a plan needs, SI units. Frames: world = robot base.
struct PlannerConfig {
  RobotModel robot = RobotModel::builtin("panda");
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();   ///< TCP in the tip link frame, z = approach
  Eigen::VectorXd start;                                    ///< seed configuration, rad (size N)
  Eigen::Isometry3d mesh_pose = Eigen::Isometry3d::Identity();  ///< mesh frame in world
  SurfaceType surface_type = SurfaceType::SoT;
  Eigen::Isometry3d surface_frame = Eigen::Isometry3d::Identity();  ///< S_f in the mesh frame, z along A
  ToolSide tool_side = ToolSide::Auto;
  TaskConstraints task;
  double du = 0.01;  ///< m
  double dv = 0.01;  ///< m
  PatternOptions pattern;
  double speed = 0.10;  ///< m/s
  FeasibilityOptions feasibility;
  PathOptions path;     ///< offset, max_angle and tool are taken from task/tool above
  TimingOptions timing; ///< speed and tool are taken from above
  bool allow_uncovered = false;  ///< plan on when cells lie beyond omega/2 (+ tolerance) of every pass (else fail)
  CollisionOptions collision;  ///< arm, tool body, part and cell obstacles; checked in Stage B and on every timed sample
  SprayOptions spray;   ///< the gun for the coat simulation; its standoff is task.offset

  /// Every problem with the config, each naming its field ("task.offset must be > 0, got -0.1"); empty if valid.
  std::vector<std::string> validate() const;
};

/// The first timed sample where two bodies come nearer than their threshold (failed_stage "collision"),
/// or, when Stage B fails with a region cut off by collisions, what collides at that region's first cell.
struct CollisionHit {
  int sample = -1;      ///< index into trajectory.time; -1 = none
  double time = 0.0;    ///< s
  int waypoint = -1;    ///< the waypoint at or before that time
  int cell = -1;        ///< Stage B: a cell of a region cut off by collisions (sample is then -1)
  CollisionCheck check; ///< the bodies, their distance (negative = penetration) and the threshold, m
};

struct PlanResult {
  bool feasible = false;
  std::string reason;                 ///< empty when feasible
  std::string failed_stage;           ///< "feasibility", "pattern", "path", "collision" or empty
  int normal_sign = +1;               ///< tool side chosen: +1 winding normals, -1 flipped
  UvMap uv_map;                       ///< in the mesh frame
  std::vector<UvCell> cells;          ///< grid cells, world frame (points and normals)
  std::vector<std::vector<Eigen::Vector2d>> uv_boundary;  ///< boundary polygons of the uv domain, m
  double du = 0, dv = 0;
  FeasibilityResult feasibility;
  PatternResult pattern;              ///< waypoints in the world frame
  PathResult path;
  Trajectory trajectory;
  PlanMetrics metrics;
  CollisionHit collision;             ///< set when failed_stage is "collision", or Stage B names colliding bodies
  double collision_margin = 0.0;      ///< m, Stage B's largest pair margin (CollisionWorld::stride_margin; 0 when off)
  CoatResult coat;                    ///< thickness per input-mesh vertex; statistics leave out a band of spray.width / 2 along the uv boundary
  std::map<std::string, double> timings_s;  ///< per stage, s

  const std::vector<Waypoint>& waypoints() const { return pattern.waypoints; }
  const std::vector<Eigen::VectorXd>& joint_path() const { return path.joints; }
};

/// Runs the stages in order. Cheap to copy; separate Planner objects are safe in separate threads.
class Planner {
 public:
  /// Throws InvalidInputError listing every problem of config.validate().
  explicit Planner(PlannerConfig config);
  const PlannerConfig& config() const { return config_; }
  /// Plans on the mesh (metres, mesh frame). Throws MeshError for an unusable mesh; an uncoverable
  /// surface is a result with feasible = false and a reason. `cancel` set to true stops early (reason "cancelled").
  PlanResult plan(const Vertices& vertices, const Faces& faces, const ProgressCallback& progress = {},
                  const std::atomic<bool>* cancel = nullptr) const;

 private:
  PlannerConfig config_;
};

}  // namespace freecover
