#pragma once
// Conversions shared by the bind_<area> files: 4x4 numpy <-> Eigen::Isometry3d, checked arrays.
#include <freecover/error.hpp>
#include <freecover/geometry/mesh.hpp>
#include <freecover/surface/uv_map.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

namespace freecover::bindings {

/// A 4x4 homogeneous transform from numpy; throws InvalidInputError naming `what` when it is not one.
inline Eigen::Isometry3d to_isometry(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* what = "transform") {
  if (m.rows() != 4 || m.cols() != 4)
    throw InvalidInputError(std::string(what) + " must be a 4x4 matrix, got " + std::to_string(m.rows()) + "x" +
                            std::to_string(m.cols()));
  if (!m.allFinite()) throw InvalidInputError(std::string(what) + " has non-finite entries");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0)
    throw InvalidInputError(std::string(what) + " rotation part is not a rotation matrix");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

/// The 4x4 matrix of an isometry, for numpy.
inline Eigen::Matrix4d from_isometry(const Eigen::Isometry3d& t) { return t.matrix(); }

/// A joint vector of size n with finite entries; throws InvalidInputError naming `what`.
inline Eigen::VectorXd checked_vector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index n, const char* what) {
  if (v.size() != n)
    throw InvalidInputError(std::string(what) + " must have " + std::to_string(n) + " entries, got " +
                            std::to_string(v.size()));
  if (!v.allFinite()) throw InvalidInputError(std::string(what) + " has non-finite entries");
  return v;
}

/// A 4x4 transform given as any Python object; TypeError when it is not a matrix at all.
inline Eigen::Isometry3d to_isometry(const pybind11::handle& m, const char* what) {
  try {
    return to_isometry(m.cast<Eigen::MatrixXd>(), what);
  } catch (const pybind11::cast_error&) {
    throw pybind11::type_error(std::string(what) + " must be a 4x4 matrix, got " +
                               std::string(pybind11::str(pybind11::type::handle_of(m).attr("__name__"))));
  }
}

/// "SoT" / "SoR" / "SoTR" or a SurfaceType; TypeError for anything else.
inline SurfaceType surface_type_argument(const pybind11::handle& type) {
  if (pybind11::isinstance<pybind11::str>(type)) return surface_type_from_string(type.cast<std::string>());
  try {
    return type.cast<SurfaceType>();
  } catch (const pybind11::cast_error&) {
    throw pybind11::type_error("surface type must be 'SoT', 'SoR', 'SoTR' or a SurfaceType");
  }
}

/// The arrays of a mesh-like Python object (.vertices (n, 3) floats, .faces (m, 3) integers), copied.
/// Faces must be of an integer dtype with every index in int32 range: a float or an index past 2^31
/// is an error, never silently truncated.
inline std::pair<Vertices, Faces> mesh_arrays(const pybind11::handle& mesh) {
  namespace py = pybind11;
  if (!py::hasattr(mesh, "vertices") || !py::hasattr(mesh, "faces"))
    throw InvalidInputError("mesh must have .vertices (n, 3) and .faces (m, 3) arrays");
  const py::array faces_any = py::array::ensure(mesh.attr("faces"));
  if (!faces_any || (faces_any.dtype().kind() != 'i' && faces_any.dtype().kind() != 'u'))
    throw InvalidInputError("mesh.faces must be an (m, 3) array of integer vertex indices");
  const auto vertices = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(mesh.attr("vertices"));
  const auto faces = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(faces_any);
  if (!vertices || vertices.ndim() != 2 || vertices.shape(1) != 3)
    throw InvalidInputError("mesh.vertices must be an (n, 3) array of floats");
  if (!faces || faces.ndim() != 2 || faces.shape(1) != 3)
    throw InvalidInputError("mesh.faces must be an (m, 3) array of vertex indices");
  Vertices v = Eigen::Map<const Vertices>(vertices.data(), vertices.shape(0), 3);
  Faces f(faces.shape(0), 3);
  for (py::ssize_t i = 0; i < faces.shape(0); ++i)
    for (int c = 0; c < 3; ++c) {
      const std::int64_t index = faces.at(i, c);
      if (index < 0 || index > INT32_MAX)
        throw InvalidInputError("mesh.faces: face " + std::to_string(i) + " has index " + std::to_string(index) +
                                ", outside [0, 2^31)");
      f(i, c) = static_cast<int>(index);
    }
  return {std::move(v), std::move(f)};
}

}  // namespace freecover::bindings
