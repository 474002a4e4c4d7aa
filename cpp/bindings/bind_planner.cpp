#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/config_io.hpp>
#include <freecover/planner.hpp>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <Python.h>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixI = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Rows of a 3-vector field of a list of structs, as an (n, 3) array.
template <class T, class F>
RowMatrix stack3(const std::vector<T>& items, F&& field) {
  RowMatrix out(items.size(), 3);
  for (size_t i = 0; i < items.size(); ++i) out.row(i) = field(items[i]).transpose();
  return out;
}

template <class T, class F>
RowMatrix stack2(const std::vector<T>& items, F&& field) {
  RowMatrix out(items.size(), 2);
  for (size_t i = 0; i < items.size(); ++i) out.row(i) = field(items[i]).transpose();
  return out;
}

template <class T, class F>
Eigen::VectorXi stack_int(const std::vector<T>& items, F&& field) {
  Eigen::VectorXi out(items.size());
  for (size_t i = 0; i < items.size(); ++i) out[i] = field(items[i]);
  return out;
}

/// Joint vectors as rows; an empty vector (no configuration) becomes a row of NaN.
RowMatrix stack_joints(const std::vector<Eigen::VectorXd>& qs, int dof) {
  RowMatrix out = RowMatrix::Constant(qs.size(), dof, std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < qs.size(); ++i)
    if (qs[i].size() == dof) out.row(i) = qs[i].transpose();
  return out;
}

/// Wraps the Python progress and cancel callables for use from C++ code that does not hold the GIL;
/// also turns Ctrl-C into a KeyboardInterrupt raised out of plan(). Both handles are borrowed: they
/// are plan()'s arguments and outlive the call, and no reference counting happens without the GIL.
ProgressCallback python_progress(py::handle callback, py::handle should_cancel, std::atomic<bool>* cancel) {
  return [callback, should_cancel, cancel](const std::string& stage, double fraction) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!callback.is_none()) callback(stage, fraction);
    if (!should_cancel.is_none() && py::bool_(should_cancel())) cancel->store(true);
  };
}


void bind_config(py::module_& m) {
  py::enum_<ToolSide>(m, "ToolSide")
      .value("auto", ToolSide::Auto)
      .value("normals", ToolSide::Normals)
      .value("flip", ToolSide::Flip);

  py::class_<PathOptions>(m, "PathOptions", "Algorithm 3 settings (offset, max_angle and tool come from the config)")
      .def(py::init<>())
      .def_readwrite("epsilon", &PathOptions::epsilon, "eq. 18 interpolation step, fraction of a segment")
      .def_readwrite("max_smoothing_rounds", &PathOptions::max_smoothing_rounds)
      .def_readwrite("max_joint_step", &PathOptions::max_joint_step, "rad")
      .def_readwrite("smoothing_window", &PathOptions::smoothing_window, "waypoints re-oriented before a singularity")
      .def_property(
          "roll", [](const PathOptions& o) { return std::string(to_string(o.roll)); },
          [](PathOptions& o, const std::string& s) { o.roll = tool_roll_from_string(s); },
          "travel_direction | minimal_change");

  py::class_<TimingOptions>(m, "TimingOptions", "trajectory sampling (speed and tool come from the config)")
      .def(py::init<>())
      .def_readwrite("sample_period", &TimingOptions::sample_period, "s");

  py::class_<PlannerConfig>(m, "PlannerConfig", "Everything a plan needs, SI units; world = robot base frame")
      .def(py::init<>())
      .def_readwrite("robot", &PlannerConfig::robot)
      .def_property(
          "tool", [](const PlannerConfig& c) { return from_isometry(c.tool); },
          [](PlannerConfig& c, const Eigen::MatrixXd& t) { c.tool = to_isometry(t, "tool"); }, "TCP in the tip frame, 4x4")
      .def_property(
          "mesh_pose", [](const PlannerConfig& c) { return from_isometry(c.mesh_pose); },
          [](PlannerConfig& c, const Eigen::MatrixXd& t) { c.mesh_pose = to_isometry(t, "mesh_pose"); },
          "mesh frame in world, 4x4")
      .def_property(
          "surface_frame", [](const PlannerConfig& c) { return from_isometry(c.surface_frame); },
          [](PlannerConfig& c, const Eigen::MatrixXd& t) { c.surface_frame = to_isometry(t, "surface_frame"); },
          "S_f in the mesh frame (metres), 4x4, z along the axis A")
      .def_readwrite("start", &PlannerConfig::start, "seed configuration, rad")
      .def_property(
          "surface_type", [](const PlannerConfig& c) { return std::string(to_string(c.surface_type)); },
          [](PlannerConfig& c, const py::object& t) { c.surface_type = surface_type_argument(t); })
      .def_property(
          "tool_side",
          [](const PlannerConfig& c) { return std::string(to_string(c.tool_side)); },
          [](PlannerConfig& c, const std::string& s) { c.tool_side = tool_side_from_string(s); })
      .def_readwrite("task", &PlannerConfig::task)
      .def_readwrite("du", &PlannerConfig::du, "m")
      .def_readwrite("dv", &PlannerConfig::dv, "m")
      .def_readwrite("pattern", &PlannerConfig::pattern)
      .def_readwrite("speed", &PlannerConfig::speed, "tool speed, m/s")
      .def_readwrite("feasibility", &PlannerConfig::feasibility)
      .def_readwrite("path", &PlannerConfig::path)
      .def_readwrite("timing", &PlannerConfig::timing)
      .def_readwrite("allow_uncovered", &PlannerConfig::allow_uncovered,
                     "plan on when cells lie beyond omega/2 (+ half a cell diagonal) of every pass")
      .def_readwrite("collision", &PlannerConfig::collision)
      .def_readwrite("spray", &PlannerConfig::spray)
      .def("validate", &PlannerConfig::validate, "every problem with the config, each naming its field")
      .def("to_text", &config_to_text, "the planner-config text file (what a C++ cell controller loads)")
      .def_static("from_text", &config_from_text, py::arg("text"), py::arg("source") = "planner config")
      .def("save", [](const PlannerConfig& c, const std::string& path) { save_config(c, path); }, py::arg("path"))
      .def_static("load", &load_config, py::arg("path"));
}

/// A PlanResult with the mesh pose it was planned with (to give C_0 back in the mesh frame) and the dof.
struct PyPlanResult {
  PlanResult r;
  Eigen::Isometry3d mesh_pose;
  int dof;
};

void bind_result(py::module_& m) {
  using R = PyPlanResult;
  py::class_<R>(m, "PlanResult", "Everything a plan produced; arrays in the world frame unless noted")
      .def_property_readonly("feasible", [](const R& p) { return p.r.feasible; })
      .def_property_readonly("reason", [](const R& p) { return p.r.reason; })
      .def_property_readonly("failed_stage", [](const R& p) { return p.r.failed_stage; })
      .def_property_readonly("normal_sign", [](const R& p) { return p.r.normal_sign; })
      .def_property_readonly("timings_s", [](const R& p) { return p.r.timings_s; })
      .def_property_readonly("collision",
                             [](const R& p) -> py::object {
                               const CollisionHit& h = p.r.collision;
                               if (h.sample < 0 && h.cell < 0) return py::none();
                               py::dict d;
                               d["bodies"] = py::make_tuple(h.check.body_a, h.check.body_b);
                               d["distance"] = h.check.distance;
                               d["threshold"] = h.check.threshold;
                               d["sample"] = h.sample;
                               d["time"] = h.time;
                               d["waypoint"] = h.waypoint;
                               d["cell"] = h.cell;
                               return std::move(d);
                             },
                             "the colliding bodies, distance (m, negative = overlap), sample/time/waypoint or cell; None")
      .def_property_readonly("collision_margin", [](const R& p) { return p.r.collision_margin; }, "m, Stage B's margin")
      .def_property_readonly("du", [](const R& p) { return p.r.du; })
      .def_property_readonly("dv", [](const R& p) { return p.r.dv; })
      // Stage A
      .def_property_readonly("cell_jk",
                             [](const R& p) {
                               RowMatrixI jk(p.r.cells.size(), 2);
                               for (size_t i = 0; i < p.r.cells.size(); ++i) jk.row(i) << p.r.cells[i].j, p.r.cells[i].k;
                               return jk;
                             })
      .def_property_readonly("cell_uv", [](const R& p) { return stack2(p.r.cells, [](const UvCell& c) { return c.uv; }); })
      .def_property_readonly("cell_points",
                             [](const R& p) { return stack3(p.r.cells, [](const UvCell& c) { return c.point; }); })
      .def_property_readonly("cell_normals",
                             [](const R& p) { return stack3(p.r.cells, [](const UvCell& c) { return c.normal; }); })
      .def_property_readonly("cell_component",
                             [](const R& p) {
                               const auto& comp = p.r.feasibility.component;
                               if (comp.size() == p.r.cells.size())
                                 return Eigen::VectorXi(Eigen::Map<const Eigen::VectorXi>(comp.data(), comp.size()));
                               return Eigen::VectorXi(Eigen::VectorXi::Constant(p.r.cells.size(), -1));
                             })
      .def_property_readonly("cell_status",
                             [](const R& p) {
                               std::vector<std::string> out;
                               for (CellStatus s : p.r.feasibility.status) out.emplace_back(to_string(s));
                               return out;
                             })
      .def_property_readonly("uv_boundary",
                             [](const R& p) {
                               std::vector<RowMatrix> out;
                               for (const auto& loop : p.r.uv_boundary)
                                 out.push_back(stack2(loop, [](const Eigen::Vector2d& x) { return x; }));
                               return out;
                             })
      .def_property_readonly("vertex_uv", [](const R& p) { return RowMatrix(p.r.uv_map.vertex_uv); })
      .def_property_readonly("c0",
                             [](const R& p) {
                               const Eigen::Isometry3d to_mesh = p.mesh_pose.inverse();
                               return stack3(p.r.uv_map.c0.points,
                                             [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return to_mesh * x; });
                             },
                             "curve C_0, mesh frame, v = 0 first")
      .def_property_readonly("uv_warnings", [](const R& p) { return p.r.uv_map.warnings; })
      // Stage B
      .def_property_readonly("edges",
                             [](const R& p) {
                               const auto& e = p.r.feasibility.edges;
                               RowMatrixI out(e.size(), 2);
                               for (size_t i = 0; i < e.size(); ++i) out.row(i) << e[i].first, e[i].second;
                               return out;
                             })
      .def_property_readonly("num_components", [](const R& p) { return p.r.feasibility.num_components; })
      .def_property_readonly("cell_q", [](const R& p) { return stack_joints(p.r.feasibility.cell_q, p.dof); })
      .def_property_readonly("infeasible_regions",
                             [](const R& p) {
                               py::list out;
                               for (const UnreachableRegion& region : p.r.feasibility.regions) out.append(region_dict(region));
                               return out;
                             },
                             "Stage B's regions outside the start's component (dicts: cells, kind, evidence, reason)")
      .def_property_readonly("feasibility_stats",
                             [](const R& p) {
                               const FeasibilityResult& f = p.r.feasibility;
                               py::dict d;
                               d["pairs_checked"] = f.pairs_checked;
                               d["jcells_visited"] = f.jcells_visited;
                               d["pairs_exhausted"] = f.pairs_exhausted;
                               d["pairs_budget_reached"] = f.pairs_budget_reached;
                               d["start_cell"] = f.start_cell;
                               return d;
                             })
      .def_property_readonly("pair_jcells", [](const R& p) { return p.r.feasibility.pair_jcells; },
                             "per pair checked, in order: J-cells evaluated")
      .def_property_readonly("pair_us", [](const R& p) { return p.r.feasibility.pair_us; },
                             "per pair checked, in order: wall time of the check, us")
      // Stage C
      .def_property_readonly("pattern_ok", [](const R& p) { return p.r.pattern.ok; })
      .def_property_readonly("pattern_reason", [](const R& p) { return p.r.pattern.reason; })
      .def_property_readonly("pattern_direction", [](const R& p) { return p.r.pattern.direction; }, "rad")
      .def_property_readonly("pattern_passes", [](const R& p) { return p.r.pattern.passes; })
      .def_property_readonly("pattern_breaks", [](const R& p) { return p.r.pattern.breaks; })
      .def_property_readonly("pattern_note", [](const R& p) { return p.r.pattern.note; },
                             "a rotated direction, a split into pieces, detours")
      .def_property_readonly("pattern_pieces", [](const R& p) { return p.r.pattern.pieces; })
      .def_property_readonly("pattern_detours", [](const R& p) { return p.r.pattern.detours; })
      .def_property_readonly("pattern_uncovered", [](const R& p) { return p.r.pattern.uncovered; })
      .def_property_readonly("pattern_uncovered_cells", [](const R& p) { return p.r.pattern.uncovered_cells; },
                             "grid cell indices farther than pattern_coverage_radius from every on-pass segment")
      .def_property_readonly("pattern_coverage_radius", [](const R& p) { return p.r.pattern.coverage_radius; },
                             "m, omega/2 + half a cell diagonal")
      .def_property_readonly("wp_off_part", [](const R& p) {
        return stack_int(p.r.waypoints(), [](const Waypoint& w) { return w.off_part ? 1 : 0; });
      }, "per waypoint: 1 on a pass's overshoot past the part's edge (cell -1; spray on, or off on the way back along it)")
      .def_property_readonly("wp_cell", [](const R& p) { return stack_int(p.r.waypoints(), [](const Waypoint& w) { return w.cell; }); })
      .def_property_readonly("wp_pass", [](const R& p) { return stack_int(p.r.waypoints(), [](const Waypoint& w) { return w.pass; }); })
      .def_property_readonly("wp_spray", [](const R& p) { return stack_int(p.r.waypoints(), [](const Waypoint& w) { return w.connecting ? 0 : 1; }); })
      .def_property_readonly("wp_uv", [](const R& p) { return stack2(p.r.waypoints(), [](const Waypoint& w) { return w.uv; }); })
      .def_property_readonly("wp_points",
                             [](const R& p) { return stack3(p.r.waypoints(), [](const Waypoint& w) { return w.point; }); })
      .def_property_readonly("wp_normals",
                             [](const R& p) { return stack3(p.r.waypoints(), [](const Waypoint& w) { return w.normal; }); })
      // Stage D
      .def_property_readonly("poses",
                             [](const R& p) {
                               const auto& poses = p.r.path.poses;
                               py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t(4), py::ssize_t(4)});
                               auto a = out.mutable_unchecked<3>();
                               for (size_t i = 0; i < poses.size(); ++i)
                                 for (int r = 0; r < 4; ++r)
                                   for (int c = 0; c < 4; ++c) a(i, r, c) = poses[i].matrix()(r, c);
                               return out;
                             })
      .def_property_readonly("joints", [](const R& p) { return stack_joints(p.r.path.joints, p.dof); })
      .def_property_readonly("psi",
                             [](const R& p) {
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(p.r.path.psi.data(), p.r.path.psi.size()));
                             })
      .def_property_readonly("singularities",
                             [](const R& p) {
                               py::list out;
                               for (const Singularity& s : p.r.path.singularities)
                                 out.append(py::dict(py::arg("waypoint") = s.waypoint, py::arg("kind") = s.kind,
                                                     py::arg("fixed") = s.fixed));
                               return out;
                             })
      .def_property_readonly("singularities_found", [](const R& p) { return p.r.path.singularities_found; })
      .def_property_readonly("singularities_fixed", [](const R& p) { return p.r.path.singularities_fixed; })
      .def_property_readonly("path_reason", [](const R& p) { return p.r.path.reason; })
      .def_property_readonly("path_smoothing_refused", [](const R& p) { return p.r.path.smoothing_refused; },
                             "empty when the timed path is the smoothed one, else why Stage B's own nodes were timed")
      .def_property_readonly("path_smoothing_held", [](const R& p) { return p.r.path.smoothing_held; },
                             "waypoints the node smoothing left at Stage B's nodes, where its curve broke a check")
      .def_property_readonly("failed_waypoint", [](const R& p) { return p.r.path.failed_waypoint; })
      .def_property_readonly("traj_time",
                             [](const R& p) {
                               const auto& t = p.r.trajectory.time;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(t.data(), t.size()));
                             })
      .def_property_readonly("traj_q", [](const R& p) { return RowMatrix(p.r.trajectory.q); })
      .def_property_readonly("traj_dq", [](const R& p) { return RowMatrix(p.r.trajectory.dq); })
      .def_property_readonly("traj_spray",
                             [](const R& p) {
                               const auto& s = p.r.trajectory.spray;
                               return Eigen::VectorXi(Eigen::Map<const Eigen::VectorXi>(s.data(), s.size()));
                             })
      .def_property_readonly("traj_spot", [](const R& p) { return RowMatrix(p.r.trajectory.spot); })
      .def_property_readonly("traj_spot_speed",
                             [](const R& p) {
                               const auto& v = p.r.trajectory.spot_speed;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
                             })
      .def_property_readonly("traj_psi",
                             [](const R& p) {
                               const auto& v = p.r.trajectory.psi;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
                             })
      .def_property_readonly("traj_offset",
                             [](const R& p) {
                               const auto& v = p.r.trajectory.offset;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
                             })
      .def_property_readonly("waypoint_time",
                             [](const R& p) {
                               const auto& t = p.r.trajectory.waypoint_time;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(t.data(), t.size()));
                             })
      .def_property_readonly("slowdowns",
                             [](const R& p) {
                               py::list out;
                               for (const Slowdown& s : p.r.trajectory.slowdowns)
                                 out.append(py::dict(py::arg("from_waypoint") = s.from_waypoint,
                                                     py::arg("to_waypoint") = s.to_waypoint, py::arg("speed") = s.speed,
                                                     py::arg("limit") = s.limit, py::arg("reason") = s.reason));
                               return out;
                             })
      .def_property_readonly("metrics", [](const R& p) { return metrics_as_dict(p.r.metrics); })
      .def_property_readonly("coat_thickness", [](const R& p) { return p.r.coat.thickness; },
                             "film thickness per input-mesh vertex, micrometres (empty when not planned)")
      .def_property_readonly("coat_counted",
                             [](const R& p) {
                               return Eigen::VectorXi(Eigen::Map<const Eigen::Matrix<char, Eigen::Dynamic, 1>>(
                                                          p.r.coat.counted.data(), p.r.coat.counted.size())
                                                          .cast<int>());
                             },
                             "per vertex: 1 when inside the band along the uv boundary")
      .def_property_readonly("coat_cell_thickness", [](const R& p) { return p.r.coat.cell_thickness; },
                             "film thickness at each grid cell centre, micrometres (the statistics' samples)")
      .def_property_readonly("coat_cell_counted",
                             [](const R& p) {
                               return Eigen::VectorXi(Eigen::Map<const Eigen::Matrix<char, Eigen::Dynamic, 1>>(
                                                          p.r.coat.cell_counted.data(), p.r.coat.cell_counted.size())
                                                          .cast<int>());
                             },
                             "per cell: 1 when its centre is inside the band; these enter the coat statistics")
      .def_property_readonly("coat", [](const R& p) { return coat_stats_as_dict(p.r.coat.stats); },
                             "mean_um, std_um, cv, min_um, max_um, within_10pct, area_m2")
      .def("__repr__", [](const R& p) {
        return "<PlanResult feasible=" + std::string(p.r.feasible ? "True" : "False") + " cells=" +
               std::to_string(p.r.cells.size()) + " waypoints=" + std::to_string(p.r.waypoints().size()) +
               (p.r.reason.empty() ? "" : " reason='" + p.r.reason + "'") + ">";
      });
}

}  // namespace

void bind_planner(py::module_& m) {
  bind_config(m);
  bind_result(m);
  py::class_<Planner>(m, "Planner", "Runs the stages in order: uv grid, feasibility, pattern, path, timing")
      .def(py::init<PlannerConfig>(), py::arg("config"))
      .def_property_readonly("config", &Planner::config)
      .def(
          "plan",
          [](const Planner& planner, const py::object& mesh, const py::object& progress, const py::object& cancel) {
            const auto [vertices, faces] = mesh_arrays(mesh);
            std::atomic<bool> cancelled{false};
            const ProgressCallback callback = python_progress(progress, cancel, &cancelled);
            PyPlanResult out{{}, planner.config().mesh_pose, planner.config().robot.dof()};
            {
              py::gil_scoped_release release;
              out.r = planner.plan(vertices, faces, callback, &cancelled);
            }
            return out;
          },
          py::arg("mesh"), py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
          "Plans on `mesh` (any object with .vertices (n,3) metres and .faces (m,3)); releases the GIL.\n"
          "progress(stage, fraction) is called now and then; cancel() returning True stops the plan\n"
          "(result.reason == 'cancelled').");
}

}  // namespace freecover::bindings
