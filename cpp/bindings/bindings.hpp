#pragma once
// One bind_<area> per topic, called from module.cpp.
#include <pybind11/pybind11.h>

namespace freecover {
struct PlanMetrics;
struct UnreachableRegion;
struct CoatStats;
}

namespace freecover::bindings {
/// The Table II metrics as a dict (shared by bind_path and bind_planner).
pybind11::dict metrics_as_dict(const PlanMetrics& metrics);
/// A region outside the start's component as a dict: cells (indices), status, cause, kind, evidence, reason.
pybind11::dict region_dict(const UnreachableRegion& region);

void bind_errors(pybind11::module_& m);
void bind_geometry(pybind11::module_& m);
void bind_robot(pybind11::module_& m);
void bind_surface(pybind11::module_& m);
void bind_feasibility(pybind11::module_& m);
void bind_pattern(pybind11::module_& m);
void bind_path(pybind11::module_& m);
void bind_collision(pybind11::module_& m);
void bind_planner(pybind11::module_& m);
void bind_coat(pybind11::module_& m);
/// The coat statistics as a dict with the report.json names (shared by bind_coat and bind_planner).
pybind11::dict coat_stats_as_dict(const CoatStats& stats);
}  // namespace freecover::bindings
