#pragma once
// Conversions shared by the bind_<area> files: 4x4 numpy <-> Eigen::Isometry3d, checked arrays.
#include <freecover/error.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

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

}  // namespace freecover::bindings
