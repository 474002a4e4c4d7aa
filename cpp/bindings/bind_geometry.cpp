#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/error.hpp>
#include <freecover/geometry/mesh.hpp>
#include <freecover/geometry/mesh_index.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <string>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

std::string shape_text(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) text += (i ? ", " : "") + std::to_string(a.shape(i));
  return text + (a.ndim() == 1 ? ",)" : ")");
}

/// `obj` as an (n, 3) numpy array; throws InvalidInputError naming `what` otherwise.
py::array as_n_by_3(const py::handle& obj, const char* what) {
  auto a = py::array::ensure(obj);
  if (!a) throw InvalidInputError(std::string(what) + " must be a numpy array of shape (n, 3)");
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw InvalidInputError(std::string(what) + " must have shape (n, 3), got " + shape_text(a));
  return a;
}

std::string dtype_text(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

/// Vertex array as float64 C-contiguous: no copy when it already is one.
py::array_t<double, py::array::c_style> checked_vertices(const py::handle& obj) {
  const py::array a = as_n_by_3(obj, "vertices");
  if (a.dtype().kind() != 'f') throw InvalidInputError("vertices must be a float array, got dtype " + dtype_text(a));
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

/// Face array as int32 C-contiguous: no copy when it already is one. Other integer types are
/// refused rather than narrowed silently.
py::array_t<std::int32_t, py::array::c_style> checked_faces(const py::handle& obj) {
  const py::array a = as_n_by_3(obj, "faces");
  if (!a.dtype().equal(py::dtype::of<std::int32_t>()))
    throw InvalidInputError("faces must be an int32 array, got dtype " + dtype_text(a) +
                            " (convert with faces.astype(numpy.int32))");
  return py::array_t<std::int32_t, py::array::c_style>::ensure(a);
}

/// Read-only Eigen views of the checked arrays, valid while the arrays live.
struct MeshArrays {
  py::array_t<double, py::array::c_style> vertices;
  py::array_t<std::int32_t, py::array::c_style> faces;

  MeshArrays(const py::handle& v, const py::handle& f) : vertices(checked_vertices(v)), faces(checked_faces(f)) {}
  Eigen::Map<const Vertices> vertex_view() const { return {vertices.data(), vertices.shape(0), 3}; }
  Eigen::Map<const Faces> face_view() const { return {faces.data(), faces.shape(0), 3}; }
};

Eigen::Vector3d point3(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) {
  return checked_vector(v, 3, what);
}

std::string vector_text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

std::string repr(const SurfacePoint& s) {
  std::ostringstream out;
  out << "SurfacePoint(face=" << s.face << ", barycentric=" << vector_text(s.barycentric)
      << ", point=" << vector_text(s.point) << ", distance=" << s.distance << ")";
  return out.str();
}

std::string repr(const MeshIndex& index) {
  std::ostringstream out;
  out << "MeshIndex(vertices=" << index.vertices().rows() << ", faces=" << index.num_faces()
      << ", area=" << index.area() << " m^2)";
  return out.str();
}

}  // namespace

void bind_geometry(py::module_& m) {
  m.def(
      "validate_mesh",
      [](const py::handle& vertices, const py::handle& faces) {
        const MeshArrays arrays(vertices, faces);
        validate_mesh(arrays.vertex_view(), arrays.face_view());
      },
      py::arg("vertices"), py::arg("faces"),
      "Raise MeshError naming the first bad vertex or face (empty, non-finite, index out of range, degenerate). "
      "vertices: float (n, 3) metres; faces: int32 (m, 3).");

  py::class_<SurfacePoint>(m, "SurfacePoint", "A point on the mesh: face, barycentric weights, position (m), distance (m).")
      .def_readonly("face", &SurfacePoint::face, "face index")
      .def_readonly("barycentric", &SurfacePoint::barycentric, "weights of the face's 3 vertices, sum 1")
      .def_readonly("point", &SurfacePoint::point, "position, metres, mesh frame")
      .def_readonly("distance", &SurfacePoint::distance,
                    "metres: along the ray for first_hit, to the query point for closest_point")
      .def("__repr__", [](const SurfacePoint& s) { return repr(s); });

  py::class_<MeshIndex>(m, "MeshIndex", "Immutable spatial index (AABB tree) over a triangle mesh; thread-safe queries.")
      .def(py::init([](const py::handle& vertices, const py::handle& faces) {
             const MeshArrays arrays(vertices, faces);
             const auto v = arrays.vertex_view();
             const auto f = arrays.face_view();
             py::gil_scoped_release release;  // the build touches no Python object
             return std::make_unique<MeshIndex>(v, f);
           }),
           py::arg("vertices"), py::arg("faces"), "vertices: float (n, 3) metres; faces: int32 (m, 3). Raises MeshError.")
      .def(
          "first_hit",
          [](const MeshIndex& index, const Eigen::Ref<const Eigen::VectorXd>& origin,
             const Eigen::Ref<const Eigen::VectorXd>& direction, double max_distance) {
            return index.first_hit(point3(origin, "origin"), point3(direction, "direction"), max_distance);
          },
          py::arg("origin"), py::arg("direction"), py::arg("max_distance") = std::numeric_limits<double>::infinity(),
          "Nearest face hit by the ray (either side), within max_distance metres; None when it misses.")
      .def(
          "closest_point",
          [](const MeshIndex& index, const Eigen::Ref<const Eigen::VectorXd>& p) {
            return index.closest_point(point3(p, "point"));
          },
          py::arg("p"), "Closest point of the mesh to p (metres).")
      .def(
          "barycentric",
          [](const MeshIndex& index, int face, const Eigen::Ref<const Eigen::VectorXd>& p) {
            return index.barycentric(face, point3(p, "point"));
          },
          py::arg("face"), py::arg("p"), "Barycentric weights of p projected onto the face's plane.")
      .def(
          "face_normal", [](const MeshIndex& index, int face) -> Eigen::Vector3d { return index.face_normal(face); },
          py::arg("face"), "Unit normal of the face from its winding.")
      .def_property_readonly("area", &MeshIndex::area, "total area, square metres")
      .def_property_readonly("num_faces", &MeshIndex::num_faces)
      .def_property_readonly("vertices", &MeshIndex::vertices, py::return_value_policy::reference_internal,
                             "read-only (n, 3) view, metres")
      .def_property_readonly("faces", &MeshIndex::faces, py::return_value_policy::reference_internal,
                             "read-only (m, 3) view")
      .def("__repr__", [](const MeshIndex& index) { return repr(index); });
}

}  // namespace freecover::bindings
