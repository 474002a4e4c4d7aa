#pragma once
/// freecover's error types: every error the core raises derives from freecover::Error.
/// An expected outcome (a surface that cannot be covered) is a result, never an exception.

#include <stdexcept>
#include <string>

namespace freecover {

/// Base of every error freecover throws.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// A value passed to the API is out of range, of the wrong size or not finite; the message names it.
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// The triangle mesh is unusable (empty, non-finite, bad indices, degenerate faces); the message names the face or vertex.
class MeshError : public Error {
 public:
  using Error::Error;
};

/// The robot description is unusable (bad URDF, unknown link or joint, no chain); the message names the link or joint.
class RobotModelError : public Error {
 public:
  using Error::Error;
};

}  // namespace freecover
