// Python bindings of the surface area: SurfaceType, curve_c0, build_uv_map, UvMap, build_uv_grid, UvGrid.
#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/error.hpp>
#include <freecover/surface/uv_grid.hpp>
#include <freecover/surface/uv_map.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <sstream>
#include <string>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

/// A MeshIndex from Python: a fc.MeshIndex as is, or any object with .vertices (n, 3) and .faces (m, 3).
class MeshArgument {
 public:
  explicit MeshArgument(const py::object& mesh) {
    if (py::isinstance<MeshIndex>(mesh)) {
      index_ = &mesh.cast<const MeshIndex&>();
      return;
    }
    const auto [vertices, faces] = mesh_arrays(mesh);
    owned_ = std::make_unique<MeshIndex>(vertices, faces);
    index_ = owned_.get();
  }
  const MeshIndex& operator*() const { return *index_; }

 private:
  std::unique_ptr<MeshIndex> owned_;
  const MeshIndex* index_ = nullptr;
};

Eigen::Isometry3d frame_argument(const py::object& frame) {
  if (frame.is_none()) return Eigen::Isometry3d::Identity();
  return to_isometry(py::handle(frame), "frame");
}

Eigen::MatrixXd curve_points(const Curve& curve) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(curve.points.size()), 3);
  for (std::size_t i = 0; i < curve.points.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = curve.points[i].transpose();
  return out;
}

/// An (N, C) array of one field of every cell.
template <class Field>
Eigen::MatrixXd cell_rows(const UvGrid& grid, int columns, Field&& field) {
  Eigen::MatrixXd out(grid.size(), columns);
  for (int i = 0; i < grid.size(); ++i) out.row(i) = field(grid.cell(i)).transpose();
  return out;
}

std::string repr(const UvMap& map) {
  std::ostringstream s;
  s << "UvMap(type=" << to_string(map.type) << ", vertices=" << map.vertex_uv.rows()
    << ", c0_length=" << map.c0.length() << " m, warnings=" << map.warnings.size() << ")";
  return s.str();
}

std::string repr(const UvGrid& grid) {
  std::ostringstream s;
  s << "UvGrid(type=" << to_string(grid.uv_map().type) << ", cells=" << grid.size() << ", du=" << grid.du()
    << " m, dv=" << grid.dv() << " m, positions=" << grid.num_u() << "x" << grid.num_v() << ")";
  return s.str();
}

}  // namespace

void bind_surface(py::module_& m) {
  py::enum_<SurfaceType>(m, "SurfaceType", "The paper's surface types (Section III-A).")
      .value("SoT", SurfaceType::SoT, "translation of curve C along the S_f z axis")
      .value("SoR", SurfaceType::SoR, "rotation of curve C about the S_f z axis")
      .value("SoTR", SurfaceType::SoTR, "C swept along the curve U in the xy-plane of S_f");

  m.def(
      "curve_c0",
      [](const py::object& mesh, const py::object& type, const py::object& frame) {
        const MeshArgument index(mesh);
        return curve_points(curve_c0(*index, surface_type_argument(type), frame_argument(frame)));
      },
      py::arg("mesh"), py::arg("type"), py::arg("frame") = py::none(),
      "Curve C_0 for the surface type and S_f (4x4, mesh frame) as a (K, 3) array, v = 0 first; empty when the "
      "section misses the mesh.");

  py::class_<UvMap>(m, "UvMap", "Per-vertex (u, v) arc-length coordinates (m) and the curve C_0.")
      .def_readonly("type", &UvMap::type)
      .def_property_readonly("frame", [](const UvMap& map) { return from_isometry(map.frame); }, "S_f in the mesh frame, 4x4")
      .def_readonly("vertex_uv", &UvMap::vertex_uv, "(n, 2) u, v per vertex, m; NaN where no section reaches")
      .def_readonly("vertex_u_period", &UvMap::vertex_u_period, "SoR: 2 pi r per vertex, m (empty otherwise)")
      .def_property_readonly("c0", [](const UvMap& map) { return curve_points(map.c0); }, "(K, 3) curve C_0, mesh frame")
      .def_property_readonly("c0_length", [](const UvMap& map) { return map.c0.length(); }, "length of C_0, m")
      .def_readonly("warnings", &UvMap::warnings)
      .def("__repr__", [](const UvMap& map) { return repr(map); });

  m.def(
      "build_uv_map",
      [](const py::object& mesh, const py::object& type, const py::object& frame) {
        const MeshArgument index(mesh);
        const SurfaceType t = surface_type_argument(type);
        const Eigen::Isometry3d f = frame_argument(frame);
        py::gil_scoped_release release;
        return build_uv_map(*index, t, f);
      },
      py::arg("mesh"), py::arg("type"), py::arg("frame") = py::none(),
      "The uv map of Section III-C. Raises InvalidInputError when the type and frame do not fit the mesh.");

  py::class_<UvGrid>(m, "UvGrid", "Cells of du x dv on the uv domain (Section III-D); positions in the mesh frame.")
      .def_property_readonly("du", &UvGrid::du)
      .def_property_readonly("dv", &UvGrid::dv)
      .def_property_readonly("size", &UvGrid::size)
      .def("__len__", &UvGrid::size)
      .def_property_readonly("uv_min", &UvGrid::uv_min)
      .def_property_readonly("num_u", &UvGrid::num_u)
      .def_property_readonly("num_v", &UvGrid::num_v)
      .def_property_readonly("jk", [](const UvGrid& g) {
        Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> out(g.size(), 2);
        for (int i = 0; i < g.size(); ++i) out.row(i) << g.cell(i).j, g.cell(i).k;
        return out;
      })
      .def_property_readonly("uv", [](const UvGrid& g) { return cell_rows(g, 2, [](const UvCell& c) { return c.uv; }); })
      .def_property_readonly("points", [](const UvGrid& g) { return cell_rows(g, 3, [](const UvCell& c) { return c.point; }); })
      .def_property_readonly("normals", [](const UvGrid& g) { return cell_rows(g, 3, [](const UvCell& c) { return c.normal; }); })
      .def_property_readonly("faces", [](const UvGrid& g) {
        Eigen::VectorXi out(g.size());
        for (int i = 0; i < g.size(); ++i) out[i] = g.cell(i).face;
        return out;
      })
      .def("index", &UvGrid::index, py::arg("j"), py::arg("k"), "cell index at (j, k), -1 outside the domain")
      .def("cell_at", &UvGrid::cell_at, py::arg("uv"), "index of the cell containing uv, -1 outside")
      .def("neighbours", &UvGrid::neighbours, py::arg("index"), py::arg("eight") = false)
      .def_property_readonly("boundary", [](const UvGrid& g) {
        std::vector<Eigen::MatrixXd> loops;
        for (const auto& loop : g.boundary()) {
          Eigen::MatrixXd a(static_cast<Eigen::Index>(loop.size()), 2);
          for (std::size_t i = 0; i < loop.size(); ++i) a.row(static_cast<Eigen::Index>(i)) = loop[i].transpose();
          loops.push_back(std::move(a));
        }
        return loops;
      }, "uv boundary polygons, (K, 2) each: the outer one counter-clockwise first, then holes")
      .def("surface_at", &UvGrid::surface_at, py::arg("uv"), "SurfacePoint at uv, or None outside the domain")
      .def("uv_of", &UvGrid::uv_of, py::arg("face"), py::arg("barycentric"))
      .def_property_readonly("uv_map", &UvGrid::uv_map, py::return_value_policy::copy)
      .def("__repr__", [](const UvGrid& g) { return repr(g); });

  m.def(
      "build_uv_grid",
      [](const py::object& mesh, const py::object& type, const py::object& frame, std::pair<double, double> cell,
         int normal_sign) {
        const MeshArgument index(mesh);
        const SurfaceType t = surface_type_argument(type);
        const Eigen::Isometry3d f = frame_argument(frame);
        py::gil_scoped_release release;
        return UvGrid(*index, build_uv_map(*index, t, f), cell.first, cell.second, normal_sign);
      },
      py::arg("mesh"), py::arg("type"), py::arg("frame") = py::none(), py::arg("cell") = std::make_pair(0.01, 0.01),
      py::arg("normal_sign") = 1,
      "uv map + grid: cells of cell = (du, dv) m; normal_sign = -1 flips the mesh normals to the tool side.");
}

}  // namespace freecover::bindings
