#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/feasibility/feasibility_checker.hpp>

#include <pybind11/stl.h>

#include <limits>
#include <sstream>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using IndexPairs = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// A FeasibilityResult with the robot's dof, so cell_q is a (cells, dof) array even when empty.
struct FeasibilityReport {
  FeasibilityResult r;
  int dof = 0;
};


/// Configurations as rows; a missing one (size 0) is a row of NaN.
RowMatrix joint_rows(const std::vector<Eigen::VectorXd>& qs, int dof) {
  RowMatrix out = RowMatrix::Constant(static_cast<Eigen::Index>(qs.size()), dof,
                                      std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < qs.size(); ++i)
    if (qs[i].size() == dof) out.row(static_cast<Eigen::Index>(i)) = qs[i].transpose();
  return out;
}


template <class Enum>
std::vector<std::string> names(const std::vector<Enum>& values) {
  std::vector<std::string> out;
  out.reserve(values.size());
  for (Enum v : values) out.emplace_back(to_string(v));
  return out;
}

void bind_task(py::module_& m) {
  py::class_<TaskConstraints>(m, "TaskConstraints", "The coverage task: standoff d along the approach vector, tilt limit alpha")
      .def(py::init([](double offset, double max_angle, double offset_tolerance) {
             return TaskConstraints{offset, max_angle, offset_tolerance};
           }),
           py::arg("offset") = TaskConstraints{}.offset, py::arg("max_angle") = TaskConstraints{}.max_angle,
           py::arg("offset_tolerance") = TaskConstraints{}.offset_tolerance)
      .def_readwrite("offset", &TaskConstraints::offset, "d, m: TCP to surface along the approach vector")
      .def_readwrite("max_angle", &TaskConstraints::max_angle, "alpha, rad: angle between a and -b")
      .def_readwrite("offset_tolerance", &TaskConstraints::offset_tolerance,
                     "m, half-width of the accepted band |t - d|; 0 = derived from the joint step")
      .def("__repr__", [](const TaskConstraints& t) {
        std::ostringstream out;
        out << "TaskConstraints(offset=" << t.offset << ", max_angle=" << t.max_angle
            << ", offset_tolerance=" << t.offset_tolerance << ")";
        return out.str();
      });
}

void bind_options(py::module_& m) {
  py::class_<FeasibilityOptions>(m, "FeasibilityOptions", "Algorithm 1-2 settings: joint step, seed, budget, variant")
      .def(py::init([](double step, std::uint64_t seed, std::int64_t max_jcells_per_pair, const std::string& variant,
                       bool eight_neighbours, std::int64_t max_jcells_per_edge) {
             FeasibilityOptions o;
             o.step = step;
             o.seed = seed;
             o.max_jcells_per_pair = max_jcells_per_pair;
             o.variant = search_variant_from_string(variant);
             o.eight_neighbours = eight_neighbours;
             o.max_jcells_per_edge = max_jcells_per_edge;
             return o;
           }),
           py::arg("step") = kDefaultJointStep, py::arg("seed") = FeasibilityOptions{}.seed,
           py::arg("max_jcells_per_pair") = FeasibilityOptions{}.max_jcells_per_pair, py::arg("variant") = "continuation",
           py::arg("eight_neighbours") = false,
           py::arg("max_jcells_per_edge") = FeasibilityOptions{}.max_jcells_per_edge)
      .def_readwrite("step", &FeasibilityOptions::step, "delta q, rad")
      .def_readwrite("seed", &FeasibilityOptions::seed)
      .def_readwrite("max_jcells_per_pair", &FeasibilityOptions::max_jcells_per_pair)
      .def_readwrite("max_jcells_per_edge", &FeasibilityOptions::max_jcells_per_edge,
                     "budget for a pair whose target cell is already reached (it can only add an edge)")
      .def_property(
          "variant", [](const FeasibilityOptions& o) { return std::string(to_string(o.variant)); },
          [](FeasibilityOptions& o, const std::string& name) { o.variant = search_variant_from_string(name); },
          "'continuation' (default), 'ik_walk', 'paper' (Algorithm 2) or 'pseudo_inverse'")
      .def_readwrite("eight_neighbours", &FeasibilityOptions::eight_neighbours)
      .def_readwrite("verdict_only", &FeasibilityOptions::verdict_only,
                     "stop at the first cell no rescue reaches and the first cut-off region (a yes is the full search's)")
      .def("__repr__", [](const FeasibilityOptions& o) {
        std::ostringstream out;
        out << "FeasibilityOptions(step=" << o.step << ", seed=" << o.seed
            << ", max_jcells_per_pair=" << o.max_jcells_per_pair << ", max_jcells_per_edge=" << o.max_jcells_per_edge
            << ", variant='" << to_string(o.variant)
            << "', eight_neighbours=" << (o.eight_neighbours ? "True" : "False") << ")";
        return out.str();
      });
}

void bind_result(py::module_& m) {
  using R = FeasibilityReport;
  py::class_<R>(m, "FeasibilityResult", "Connectivity graph G over the uv cells, with the reason when infeasible")
      .def_property_readonly("feasible", [](const R& p) { return p.r.feasible; })
      .def_property_readonly("reason", [](const R& p) { return p.r.reason; })
      .def_property_readonly("edges",
                             [](const R& p) {
                               IndexPairs e(static_cast<Eigen::Index>(p.r.edges.size()), 2);
                               for (size_t i = 0; i < p.r.edges.size(); ++i)
                                 e.row(static_cast<Eigen::Index>(i)) << p.r.edges[i].first, p.r.edges[i].second;
                               return e;
                             },
                             "(E, 2) int: cell pairs linked in G")
      .def_property_readonly("component",
                             [](const R& p) {
                               return Eigen::Map<const Eigen::VectorXi>(p.r.component.data(),
                                                                        static_cast<Eigen::Index>(p.r.component.size()))
                                   .eval();
                             },
                             "per cell: component id, 0 = the start cell's, -1 = unreached")
      .def_property_readonly("num_components", [](const R& p) { return p.r.num_components; })
      .def_property_readonly("cell_q", [](const R& p) { return joint_rows(p.r.cell_q, p.dof); },
                             "(cells, dof) rad; NaN rows where no configuration was reached")
      .def_property_readonly("status", [](const R& p) { return names(p.r.status); })
      .def_property_readonly("cause", [](const R& p) { return names(p.r.cause); })
      .def_property_readonly("regions",
                             [](const R& p) {
                               py::list out;
                               for (const UnreachableRegion& region : p.r.regions) out.append(region_dict(region));
                               return out;
                             })
      .def_property_readonly("start_cell", [](const R& p) { return p.r.start_cell; })
      .def_property_readonly("offset_tolerance", [](const R& p) { return p.r.offset_tolerance; }, "m")
      .def_property_readonly("counters",
                             [](const R& p) {
                               py::dict d;
                               d["pairs_checked"] = p.r.pairs_checked;
                               d["jcells_visited"] = p.r.jcells_visited;
                               d["pairs_exhausted"] = p.r.pairs_exhausted;
                               d["pairs_budget_reached"] = p.r.pairs_budget_reached;
                               return d;
                             })
      .def_property_readonly("pair_jcells", [](const R& p) { return p.r.pair_jcells; },
                             "per pair checked, in order: J-cells evaluated")
      .def_property_readonly("pair_us", [](const R& p) { return p.r.pair_us; },
                             "per pair checked, in order: wall time of the check, us")
      .def_property_readonly("edge_chains",
                             [](const R& p) {
                               std::vector<RowMatrix> out;
                               for (const auto& chain : p.r.edge_chains) out.push_back(joint_rows(chain, p.dof));
                               return out;
                             },
                             "per edge: (L, dof) configurations one step apart (keep_chains=True)")
      .def("__repr__", [](const R& p) {
        return "<FeasibilityResult feasible=" + std::string(p.r.feasible ? "True" : "False") +
               " cells=" + std::to_string(p.r.component.size()) + " edges=" + std::to_string(p.r.edges.size()) +
               " components=" + std::to_string(p.r.num_components) + ">";
      });
}

}  // namespace

py::dict region_dict(const UnreachableRegion& region) {
  py::dict d;
  d["status"] = to_string(region.status);
  d["cause"] = to_string(region.cause);
  d["cells"] = region.cells;
  d["uv_min"] = region.uv_min;
  d["uv_max"] = region.uv_max;
  d["reason"] = region.reason;
  d["kind"] = region.kind;
  py::dict evidence;
  for (const auto& [key, value] : region.evidence) evidence[py::str(key)] = value;
  if (!region.blocking.empty()) evidence["blocking"] = region.blocking;
  d["evidence"] = evidence;
  return d;
}

void bind_feasibility(py::module_& m) {
  bind_task(m);
  bind_options(m);
  bind_result(m);
  m.def(
      "check_feasibility",
      [](const RobotModel& robot, const Eigen::MatrixXd& tool, const MeshIndex& mesh, const UvGrid& grid,
         int normal_sign, const TaskConstraints& task, const FeasibilityOptions& options,
         const Eigen::Ref<const Eigen::VectorXd>& q_start, int start_cell, bool keep_chains) {
        const Eigen::Isometry3d tcp = to_isometry(tool, "tool");
        const Eigen::VectorXd q = checked_vector(q_start, robot.dof(), "q_start");
        py::gil_scoped_release release;  // the search touches no Python object
        const TaskConstraintEvaluator constraints(robot, tcp, mesh, grid, normal_sign, task, options.step);
        const FeasibilityChecker checker(constraints, robot, options);
        return FeasibilityReport{checker.run(q, start_cell, keep_chains), robot.dof()};
      },
      py::arg("robot"), py::arg("tool"), py::arg("mesh_index"), py::arg("grid"), py::arg("normal_sign"),
      py::arg("task"), py::arg("options"), py::arg("q_start"), py::arg("start_cell") = -1,
      py::arg("keep_chains") = false,
      "Algorithms 1-2 on the grid (mesh, grid and robot in the robot base frame; tool: 4x4 TCP in the tip frame). "
      "start_cell -1: the cell nearest to where the tool aims in q_start.");
}

}  // namespace freecover::bindings
