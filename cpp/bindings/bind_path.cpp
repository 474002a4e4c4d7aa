#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/path/metrics.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>

#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;

namespace freecover::bindings {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// An (n, 3) array, or InvalidInputError naming `what`.
void check_rows_of_3(const RowMatrix& a, const char* what) {
  if (a.cols() != 3) throw InvalidInputError(std::string(what) + " must be an (n, 3) array, got " +
                                             std::to_string(a.rows()) + "x" + std::to_string(a.cols()));
}

Eigen::Isometry3d tool_or_identity(const std::optional<Eigen::MatrixXd>& tool) {
  return tool ? to_isometry(*tool, "tool") : Eigen::Isometry3d::Identity();
}

/// Waypoints from arrays: points h (n, 3), normals b (n, 3) toward the tool, optional pass ids (n,).
std::vector<Waypoint> make_waypoints(const RowMatrix& points, const std::optional<RowMatrix>& normals,
                                     const std::optional<Eigen::VectorXi>& passes) {
  check_rows_of_3(points, "points");
  if (normals) {
    check_rows_of_3(*normals, "normals");
    if (normals->rows() != points.rows())
      throw InvalidInputError("normals must have one row per point, got " + std::to_string(normals->rows()) +
                              " for " + std::to_string(points.rows()) + " points");
  }
  if (passes && passes->size() != points.rows())
    throw InvalidInputError("passes must have one entry per point, got " + std::to_string(passes->size()) +
                            " for " + std::to_string(points.rows()) + " points");
  std::vector<Waypoint> out(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    out[i].point = points.row(i).transpose();
    if (normals) out[i].normal = normals->row(i).transpose();
    if (passes) out[i].pass = (*passes)[i];
  }
  return out;
}

RowMatrix stack_rows(const std::vector<Eigen::VectorXd>& rows) {
  RowMatrix out(rows.size(), rows.empty() ? 0 : rows.front().size());
  for (size_t i = 0; i < rows.size(); ++i) out.row(i) = rows[i].transpose();
  return out;
}

Eigen::VectorXd as_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::VectorXi as_int_vector(const std::vector<int>& v) {
  return Eigen::Map<const Eigen::VectorXi>(v.data(), static_cast<Eigen::Index>(v.size()));
}

py::array_t<double> stack_poses(const std::vector<Eigen::Isometry3d>& poses) {
  py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto view = out.mutable_unchecked<3>();
  for (size_t i = 0; i < poses.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) view(i, r, c) = poses[i].matrix()(r, c);
  return out;
}

py::list singularity_dicts(const std::vector<Singularity>& all) {
  py::list out;
  for (const Singularity& s : all) out.append(py::dict(py::arg("waypoint") = s.waypoint, py::arg("kind") = s.kind,
                                                       py::arg("fixed") = s.fixed));
  return out;
}

py::list slowdown_dicts(const std::vector<Slowdown>& all) {
  py::list out;
  for (const Slowdown& s : all)
    out.append(py::dict(py::arg("from_waypoint") = s.from_waypoint, py::arg("to_waypoint") = s.to_waypoint,
                        py::arg("speed") = s.speed, py::arg("limit") = s.limit,
                        py::arg("reason") = s.reason));
  return out;
}

std::string repr(const PathResult& r) {
  return "PathResult(feasible=" + std::string(r.feasible ? "True" : "False") +
         ", waypoints=" + std::to_string(r.poses.size()) + ", singularities_found=" +
         std::to_string(r.singularities_found) + ", singularities_fixed=" + std::to_string(r.singularities_fixed) +
         (r.feasible ? "" : ", reason='" + r.reason + "'") + ")";
}

std::string repr(const Trajectory& t) {
  return "Trajectory(samples=" + std::to_string(t.time.size()) + ", duration=" + std::to_string(t.duration()) +
         " s, slowdowns=" + std::to_string(t.slowdowns.size()) + ")";
}

}  // namespace

py::dict metrics_as_dict(const PlanMetrics& m) {
  return py::dict(py::arg("max_psi_deg") = m.max_psi_deg, py::arg("avg_psi_deg") = m.avg_psi_deg,
                  py::arg("max_speed_cm_s") = m.max_speed_cm_s, py::arg("avg_speed_cm_s") = m.avg_speed_cm_s,
                  py::arg("avg_accel_cm_s2") = m.avg_accel_cm_s2, py::arg("exec_time_min") = m.exec_time_min,
                  py::arg("peak_joint_velocity_fraction") = m.peak_joint_velocity_fraction,
                  py::arg("min_joint_limit_margin") = m.min_joint_limit_margin,
                  py::arg("pass_spacing_mean") = m.pass_spacing_mean, py::arg("pass_spacing_cv") = m.pass_spacing_cv,
                  py::arg("max_psi_samples_deg") = m.max_psi_samples_deg,
                  py::arg("max_psi_spray_off_deg") = m.max_psi_spray_off_deg, py::arg("samples_off_surface") = m.samples_off_surface,
                  py::arg("spot_within_5pct_on_pass") = m.spot_within_5pct_on_pass,
                  py::arg("spot_min_on_pass_m_s") = m.spot_min_on_pass_m_s);
}

void bind_path(py::module_& m) {
  py::class_<PathResult>(m, "PathResult", "Stage D: TCP poses P, joint path Q and the singularity log (Algorithm 3)")
      .def_readonly("feasible", &PathResult::feasible)
      .def_readonly("reason", &PathResult::reason, "'no feasible solution at waypoint i: ...' when not feasible")
      .def_readonly("failed_waypoint", &PathResult::failed_waypoint, "-1 when feasible")
      .def_property_readonly("poses", [](const PathResult& r) { return stack_poses(r.poses); },
                             "(M, 4, 4) TCP poses, base frame; z = approach a_i")
      .def_property_readonly("joints", [](const PathResult& r) { return stack_rows(r.joints); }, "(M, N) rad")
      .def_property_readonly("psi", [](const PathResult& r) { return as_vector(r.psi); },
                             "(M,) rad, angle between a_i and -b_i")
      .def_property_readonly("singularities", [](const PathResult& r) { return singularity_dicts(r.singularities); },
                             "[{waypoint, kind, fixed}], kind: joint_limit | ik_failed | joint_jump | cartesian")
      .def_readonly("singularities_found", &PathResult::singularities_found)
      .def_readonly("singularities_fixed", &PathResult::singularities_fixed)
      .def("__repr__", [](const PathResult& r) { return repr(r); });

  py::class_<Trajectory>(m, "Trajectory", "A timed joint trajectory through the waypoints, at rest at both ends")
      .def_property_readonly("time", [](const Trajectory& t) { return as_vector(t.time); }, "(S,) s")
      .def_property_readonly("q", [](const Trajectory& t) { return RowMatrix(t.q); }, "(S, N) rad")
      .def_property_readonly("dq", [](const Trajectory& t) { return RowMatrix(t.dq); }, "(S, N) rad/s")
      .def_property_readonly("ddq", [](const Trajectory& t) { return RowMatrix(t.ddq); }, "(S, N) rad/s^2")
      .def_property_readonly("waypoint_time", [](const Trajectory& t) { return as_vector(t.waypoint_time); },
                             "(M,) s, time at each waypoint")
      .def_property_readonly("slowdowns", [](const Trajectory& t) { return slowdown_dicts(t.slowdowns); },
                             "[{from_waypoint, to_waypoint, speed (m/s), limit}] where the limits slow the tool")
      .def_property_readonly("jerk", [](const Trajectory& t) { return RowMatrix(t.jerk); }, "(S, N) rad/s^3")
      .def_property_readonly("spray", [](const Trajectory& t) { return as_int_vector(t.spray); },
                             "(S,) 1 on a pass, 0 on a connecting move")
      .def_property_readonly("spot", [](const Trajectory& t) { return RowMatrix(t.spot); },
                             "(S, 3) m, where the tool axis meets the surface (NaN: missed)")
      .def_property_readonly("spot_speed", [](const Trajectory& t) { return as_vector(t.spot_speed); },
                             "(S,) m/s, spot travel from the previous sample / period")
      .def_property_readonly("psi", [](const Trajectory& t) { return as_vector(t.psi); },
                             "(S,) rad, tool axis against -normal at the spot")
      .def_property_readonly("offset", [](const Trajectory& t) { return as_vector(t.offset); },
                             "(S,) m, TCP to spot along the tool axis")
      .def_readonly("within_5pct_on_pass", &Trajectory::within_5pct_on_pass,
                    "share of the spot's pass length within +-5 % of the speed")
      .def_readonly("min_on_pass", &Trajectory::min_on_pass, "m/s, lowest spot speed on the passes (ramps left out)")
      .def_readonly("rescale_rounds", &Trajectory::rescale_rounds, "times the limits were lowered locally")
      .def_readonly("narrowed_blends", &Trajectory::narrowed_blends,
                    "corner blends narrowed so that the on-part samples hold max_angle and the offset")
      .def_readonly("stretch", &Trajectory::stretch, "uniform slowdown applied at the end (1: none)")
      .def_property_readonly("duration", &Trajectory::duration, "s")
      .def("__repr__", [](const Trajectory& t) { return repr(t); });

  m.def(
      "plan_path",
      [](const RobotModel& robot, const RowMatrix& points, const RowMatrix& normals, const Eigen::VectorXd& q_start,
         double offset, double max_angle, const std::optional<Eigen::MatrixXd>& tool, const std::string& roll,
         double epsilon, int max_smoothing_rounds, int smoothing_window, double max_joint_step,
         const std::optional<Eigen::VectorXi>& passes, const std::optional<Eigen::VectorXi>& cells,
         const std::optional<RowMatrix>& cell_seeds) {
        PathOptions o;
        o.offset = offset;
        o.max_angle = max_angle;
        o.tool = tool_or_identity(tool);
        o.roll = tool_roll_from_string(roll);
        o.epsilon = epsilon;
        o.max_smoothing_rounds = max_smoothing_rounds;
        o.smoothing_window = smoothing_window;
        o.max_joint_step = max_joint_step;
        std::vector<Waypoint> waypoints = make_waypoints(points, normals, passes);
        if (cells && cells->size() != points.rows())
          throw InvalidInputError("cells must have one entry per point, got " + std::to_string(cells->size()) +
                                  " for " + std::to_string(points.rows()) + " points");
        if (cells)
          for (Eigen::Index i = 0; i < cells->size(); ++i) waypoints[i].cell = (*cells)[i];
        std::vector<Eigen::VectorXd> seeds;
        if (cell_seeds)
          for (Eigen::Index c = 0; c < cell_seeds->rows(); ++c)
            seeds.push_back(cell_seeds->row(c).allFinite() ? Eigen::VectorXd(cell_seeds->row(c).transpose())
                                                           : Eigen::VectorXd());
        py::gil_scoped_release release;
        return plan_path(robot, waypoints, q_start, o, seeds);
      },
      py::arg("robot"), py::arg("points"), py::arg("normals"), py::arg("q_start"), py::arg("offset"),
      py::arg("max_angle"), py::arg("tool") = py::none(), py::arg("roll") = "minimal_change",
      py::arg("epsilon") = PathOptions{}.epsilon, py::arg("max_smoothing_rounds") = PathOptions{}.max_smoothing_rounds,
      py::arg("smoothing_window") = PathOptions{}.smoothing_window,
      py::arg("max_joint_step") = PathOptions{}.max_joint_step, py::arg("passes") = py::none(),
      py::arg("cells") = py::none(), py::arg("cell_seeds") = py::none(),
      "Algorithm 3: poses by eq. 17 (offset d in m, max_angle alpha in rad), IK from q_start, singularity "
      "detection and orientation smoothing. points h and normals b (toward the tool) are (M, 3), base frame; "
      "tool is the TCP in the tip frame (4x4); roll is 'minimal_change' or 'travel_direction'. cells (M,) "
      "gives each point's uv cell and cell_seeds (cells, N) rad a configuration per cell (Stage B's cell_q; "
      "NaN rows for none) where the IK is retried when the previous configuration gives a singular segment.");

  m.def(
      "time_trajectory",
      [](const RobotModel& robot, const RowMatrix& joints, double speed, const std::optional<Eigen::MatrixXd>& tool,
         double sample_period, double offset, const std::optional<std::vector<int>>& spray) {
        TimingOptions o;
        o.speed = speed;
        o.sample_period = sample_period;
        o.offset = offset;
        o.tool = tool_or_identity(tool);
        std::vector<Eigen::VectorXd> path(joints.rows());
        for (Eigen::Index i = 0; i < joints.rows(); ++i) path[i] = joints.row(i).transpose();
        py::gil_scoped_release release;
        return time_trajectory(robot, path, spray.value_or(std::vector<int>{}), o);
      },
      py::arg("robot"), py::arg("joints"), py::arg("speed"), py::arg("tool") = py::none(),
      py::arg("sample_period") = TimingOptions{}.sample_period, py::arg("offset") = TimingOptions{}.offset,
      py::arg("spray") = py::none(),
      "Times the joint path (M, N) rad time-optimally (TOPP-RA) within the joint velocity, acceleration and jerk "
      "limits, at rest at both ends, with the spot (offset m along the tool axis) at most `speed` m/s where "
      "spray (M,) is 1 at both ends of a segment (default: everywhere). Where the limits bind, the spot slows down "
      "and slowdowns says where.");

  m.def(
      "compute_metrics",
      [](const RobotModel& robot, const PathResult& path, const Trajectory& trajectory, const RowMatrix& points,
         const std::optional<Eigen::VectorXi>& passes, const std::optional<Eigen::MatrixXd>& tool) {
        return metrics_as_dict(
            compute_metrics(robot, tool_or_identity(tool), make_waypoints(points, std::nullopt, passes), path, trajectory));
      },
      py::arg("robot"), py::arg("path"), py::arg("trajectory"), py::arg("points"), py::arg("passes") = py::none(),
      py::arg("tool") = py::none(),
      "Table II figures (psi deg, TCP speed cm/s, acceleration cm/s^2, time min) plus peak joint velocity "
      "fraction, smallest joint-limit margin (rad) and pass spacing (m) measured between passes of the points.");
}

}  // namespace freecover::bindings
