#pragma once
// Input checks shared by the robot sources.

#include <freecover/error.hpp>

#include <Eigen/Core>
#include <string>

namespace freecover::detail {

/// Throws InvalidInputError naming `what` unless q has `dof` finite entries.
inline void check_joint_vector(const Eigen::VectorXd& q, int dof, const char* what) {
  if (q.size() != dof)
    throw InvalidInputError(std::string(what) + " must have " + std::to_string(dof) + " entries, got " +
                            std::to_string(q.size()));
  if (!q.allFinite()) throw InvalidInputError(std::string(what) + " has non-finite entries");
}

}  // namespace freecover::detail
