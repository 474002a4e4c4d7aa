#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/coat/coat_simulator.hpp>

#include <pybind11/stl.h>

#include <optional>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

py::dict stats_as_dict(const CoatStats& s) {
  return py::dict(py::arg("mean_um") = s.mean_um, py::arg("std_um") = s.std_um, py::arg("cv") = s.cv,
                  py::arg("min_um") = s.min_um, py::arg("max_um") = s.max_um,
                  py::arg("within_10pct") = s.within_10pct, py::arg("area_m2") = s.area_m2);
}

}  // namespace

py::dict coat_stats_as_dict(const CoatStats& stats) { return stats_as_dict(stats); }

void bind_coat(py::module_& m) {
  py::enum_<SprayProfile>(m, "SprayProfile")
      .value("gaussian", SprayProfile::Gaussian)
      .value("beta", SprayProfile::Beta);

  py::class_<SprayOptions>(m, "SprayOptions", "the spray gun (job.yaml spray:), SI units, film in micrometres")
      .def(py::init<>())
      .def_property(
          "profile", [](const SprayOptions& s) { return std::string(to_string(s.profile)); },
          [](SprayOptions& s, const std::string& name) { s.profile = spray_profile_from_string(name); },
          "'gaussian' | 'beta'")
      .def_readwrite("width", &SprayOptions::width, "footprint diameter at the nominal standoff, m")
      .def_readwrite("aspect", &SprayOptions::aspect, "footprint width along TCP y / along TCP x")
      .def_readwrite("beta", &SprayOptions::beta, "beta profile exponent, >= 1")
      .def_readwrite("flow", &SprayOptions::flow, "film-build rate, micrometres * m^2 / s")
      .def_readwrite("overshoot", &SprayOptions::overshoot, "pass run-out past the edge, m; < 0 = auto (width / 2)")
      .def("resolved_overshoot", &SprayOptions::resolved_overshoot, "m")
      .def("validate", &SprayOptions::validate)
      .def("__repr__", [](const SprayOptions& s) {
        return "<SprayOptions " + std::string(to_string(s.profile)) + " width=" + std::to_string(s.width) +
               " flow=" + std::to_string(s.flow) + ">";
      });
  m.attr("GAUSSIAN_WIDTH_SHARE") = kGaussianWidthShare;

  m.def("plane_rate", &plane_rate, py::arg("spray"), py::arg("x"), py::arg("y"),
        "film-build rate on the plane at the nominal standoff, micrometres/s (x, y in m along TCP x, y)");
  m.def("footprint_cutoff", &footprint_cutoff, py::arg("spray"), "radius where the profile is neglected, m");
  m.def("predicted_ripple", &predicted_ripple, py::arg("spray"), py::arg("spacing"),
        "(max - min) / (2 mean) of the coat of straight parallel passes `spacing` m apart on a plane");
  m.def("flat_coat_spacing", &flat_coat_spacing, py::arg("spray"), py::arg("ripple") = 0.02, py::arg("pitch") = 0.0,
        "the widest pass spacing (m) whose predicted ripple stays within `ripple` (within +-5 % of it too); "
        "with pitch > 0 (m) a multiple of it");
  m.def(
      "simulate_coat",
      [](const py::object& mesh, const std::vector<Eigen::Matrix4d>& tcp, const std::vector<double>& time,
         const SprayOptions& spray, double standoff, int normal_sign, const std::vector<int>& mask,
         const std::optional<Points>& points, const std::optional<Points>& normals) {
        const auto [vertices, faces] = mesh_arrays(mesh);
        const MeshIndex index(vertices, faces);
        std::vector<Eigen::Isometry3d> poses;
        poses.reserve(tcp.size());
        for (const Eigen::Matrix4d& t : tcp) poses.push_back(to_isometry(t, "tcp pose"));
        if (points.has_value() != normals.has_value())
          throw InvalidInputError("simulate_coat: give both points and normals, or neither");
        py::gil_scoped_release release;
        if (points) return CoatSimulator(index, *points, *normals, spray, standoff).simulate(poses, time, mask);
        return CoatSimulator(index, normal_sign, spray, standoff).simulate(poses, time, mask);
      },
      py::arg("mesh"), py::arg("tcp"), py::arg("time"), py::arg("spray"), py::arg("standoff"),
      py::arg("normal_sign") = 1, py::arg("mask") = std::vector<int>{}, py::arg("points") = py::none(),
      py::arg("normals") = py::none(),
      "film thickness per vertex (micrometres) of `mesh` (frame of the poses) sprayed from the TCP poses\n"
      "(4x4 each) at the sample times (s); mask: per sample 1 = spraying (empty = all on). With points and\n"
      "normals ((n, 3), normals toward the gun side) the thickness at those points instead.");
  m.def(
      "coat_statistics",
      [](const Eigen::VectorXd& thickness, const Eigen::VectorXd& area, const std::vector<int>& counted) {
        const std::vector<char> flags(counted.begin(), counted.end());
        return stats_as_dict(coat_statistics(thickness, area, flags));
      },
      py::arg("thickness"), py::arg("area"), py::arg("counted"),
      "area-weighted (area in m^2 per sample) mean_um, std_um, cv, min_um, max_um, within_10pct, area_m2 over the counted samples");
}

}  // namespace freecover::bindings
