// Python bindings of the pattern area: PatternKind, PatternOptions, DirectionCheck, PatternResult, plan_pattern.
#include "bindings.hpp"

#include <freecover/error.hpp>
#include <freecover/pattern/pattern_planner.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

PatternKind kind_argument(const py::object& kind) {
  if (py::isinstance<py::str>(kind)) return pattern_kind_from_string(kind.cast<std::string>());
  return kind.cast<PatternKind>();
}

// G from an (E, 2) integer array, or every 4-neighbour pair of the grid for None.
std::vector<std::pair<int, int>> edges_argument(const UvGrid& grid, const py::object& edges) {
  if (edges.is_none()) return all_neighbour_edges(grid);
  const auto a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(edges);
  if (!a || a.ndim() != 2 || a.shape(1) != 2) throw InvalidInputError("edges must be an (E, 2) integer array or None");
  std::vector<std::pair<int, int>> out;
  out.reserve(static_cast<std::size_t>(a.shape(0)));
  const auto view = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out.emplace_back(static_cast<int>(view(i, 0)), static_cast<int>(view(i, 1)));
  return out;
}

template <class T, int N, class Field>
Eigen::Matrix<T, Eigen::Dynamic, N, Eigen::RowMajor> rows(const std::vector<Waypoint>& ws, Field&& field) {
  Eigen::Matrix<T, Eigen::Dynamic, N, Eigen::RowMajor> out(static_cast<Eigen::Index>(ws.size()), N);
  for (std::size_t i = 0; i < ws.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = field(ws[i]);
  return out;
}

template <class T, class Field>
Eigen::Matrix<T, Eigen::Dynamic, 1> column(const std::vector<Waypoint>& ws, Field&& field) {
  Eigen::Matrix<T, Eigen::Dynamic, 1> out(static_cast<Eigen::Index>(ws.size()));
  for (std::size_t i = 0; i < ws.size(); ++i) out(static_cast<Eigen::Index>(i)) = field(ws[i]);
  return out;
}

std::string repr(const PatternResult& r) {
  std::ostringstream s;
  s << "PatternResult(ok=" << (r.ok ? "True" : "False") << ", waypoints=" << r.waypoints.size()
    << ", passes=" << r.passes << ", direction_deg=" << r.direction / kDeg << ", breaks=" << r.breaks
    << ", pieces=" << r.pieces << ")";
  return s.str();
}

void bind_types(py::module_& m) {
  py::enum_<PatternKind>(m, "PatternKind", "Coverage pattern on the uv grid (paper Section V)")
      .value("Raster", PatternKind::Raster)
      .value("Spiral", PatternKind::Spiral)
      .value("DualSpiral", PatternKind::DualSpiral);

  py::class_<PatternOptions>(m, "PatternOptions", "Pattern kind, spacing omega (m) and raster start direction (rad)")
      .def(py::init<>())
      .def_property(
          "kind", [](const PatternOptions& o) { return o.kind; },
          [](PatternOptions& o, const py::object& kind) { o.kind = kind_argument(kind); },
          "PatternKind or 'raster' | 'spiral' | 'dual_spiral'")
      .def_readwrite("spacing", &PatternOptions::spacing, "omega, m")
      .def_readwrite("direction", &PatternOptions::direction, "raster start direction, rad from +u; None = auto")
      .def_readwrite("direction_step", &PatternOptions::direction_step, "rad between tried start directions")
      .def("__repr__", [](const PatternOptions& o) {
        std::ostringstream s;
        s << "PatternOptions(kind='" << to_string(o.kind) << "', spacing=" << o.spacing << ", direction=";
        if (o.direction)
          s << *o.direction;
        else
          s << "None";
        s << ", direction_step=" << o.direction_step << ")";
        return s.str();
      });

  py::class_<DirectionCheck>(m, "DirectionCheck", "The start-direction test for one raster direction")
      .def_readonly("direction", &DirectionCheck::direction, "rad from +u")
      .def_property_readonly("direction_deg", [](const DirectionCheck& c) { return c.direction / kDeg; })
      .def_readonly("lines", &DirectionCheck::lines)
      .def_readonly("passes", &DirectionCheck::passes)
      .def_readonly("breaks", &DirectionCheck::breaks)
      .def_property_readonly("valid", &DirectionCheck::valid)
      .def("__repr__", [](const DirectionCheck& c) {
        return "DirectionCheck(direction_deg=" + std::to_string(c.direction / kDeg) +
               ", lines=" + std::to_string(c.lines) + ", breaks=" + std::to_string(c.breaks) + ")";
      });

  using R = PatternResult;
  py::class_<R>(m, "PatternResult", "Waypoints UV (cell centres) and their image H on the surface")
      .def_readonly("ok", &R::ok)
      .def_readonly("reason", &R::reason, "why the pattern is unusable; empty when ok")
      .def_readonly("note", &R::note, "what differs from the request (rotated direction, split domain, detours)")
      .def_property_readonly("direction_deg", [](const R& r) { return r.direction / kDeg; })
      .def_readonly("direction", &R::direction, "rad")
      .def_readonly("num_passes", &R::passes)
      .def_readonly("breaks", &R::breaks)
      .def_readonly("pieces", &R::pieces)
      .def_readonly("detours", &R::detours)
      .def_readonly("uncovered", &R::uncovered, "how many cells lie farther than coverage_radius from every pass")
      .def_readonly("uncovered_cells", &R::uncovered_cells, "grid cell indices farther than coverage_radius from every on-pass segment")
      .def_readonly("coverage_radius", &R::coverage_radius, "m, spacing / 2 + half a cell diagonal")
      .def_readonly("excluded", &R::excluded, "cells outside G's largest component")
      .def_readonly("direction_checks", &R::direction_checks)
      .def_property_readonly("cells", [](const R& r) { return column<int>(r.waypoints, [](const Waypoint& w) { return w.cell; }); })
      .def_property_readonly("passes", [](const R& r) { return column<int>(r.waypoints, [](const Waypoint& w) { return w.pass; }); },
                             "per waypoint: its pass (scan line or spiral turn)")
      .def_property_readonly("connecting",
                             [](const R& r) { return column<bool>(r.waypoints, [](const Waypoint& w) { return w.connecting; }); })
      .def_property_readonly("faces", [](const R& r) { return column<int>(r.waypoints, [](const Waypoint& w) { return w.face; }); })
      .def_property_readonly("uv", [](const R& r) { return rows<double, 2>(r.waypoints, [](const Waypoint& w) { return w.uv.transpose(); }); },
                             "(M, 2) cell centres, m")
      .def_property_readonly("points", [](const R& r) { return rows<double, 3>(r.waypoints, [](const Waypoint& w) { return w.point.transpose(); }); },
                             "(M, 3) h_i on the surface, m")
      .def_property_readonly("normals", [](const R& r) { return rows<double, 3>(r.waypoints, [](const Waypoint& w) { return w.normal.transpose(); }); },
                             "(M, 3) unit normals toward the tool")
      .def("__len__", [](const R& r) { return r.waypoints.size(); })
      .def("__repr__", &repr);
}

}  // namespace

void bind_pattern(py::module_& m) {
  bind_types(m);
  m.def(
      "plan_pattern",
      [](const UvGrid& grid, const py::object& edges, const py::object& kind, double spacing,
         std::optional<double> direction_deg, double direction_step_deg) {
        PatternOptions o;
        o.kind = kind_argument(kind);
        o.spacing = spacing;
        if (direction_deg) o.direction = *direction_deg * kDeg;
        o.direction_step = direction_step_deg * kDeg;
        std::vector<std::pair<int, int>> g = edges_argument(grid, edges);
        py::gil_scoped_release release;
        return PatternPlanner(grid, std::move(g), o).plan();
      },
      py::arg("grid"), py::arg("edges") = py::none(), py::arg("kind") = "raster", py::arg("spacing") = 0.03,
      py::arg("direction_deg") = py::none(), py::arg("direction_step_deg") = 5.0,
      "Places a pattern on the grid. edges: G as an (E, 2) int array of cell pairs, None = every 4-neighbour pair; "
      "kind: 'raster' | 'spiral' | 'dual_spiral' or a PatternKind; spacing: omega, m; direction_deg: raster start "
      "direction from +u (None = auto, the valid direction with the fewest passes).");
  m.def(
      "check_direction",
      [](const UvGrid& grid, double spacing, double direction_deg) {
        return check_direction(grid, spacing, direction_deg * kDeg);
      },
      py::arg("grid"), py::arg("spacing"), py::arg("direction_deg"),
      "The raster start-direction test for one direction (degrees from +u), on the grid's cells.");
}

}  // namespace freecover::bindings
