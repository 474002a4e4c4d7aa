#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/error.hpp>
#include <freecover/robot/ik.hpp>
#include <freecover/robot/robot_model.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <sstream>
#include <string>

namespace py = pybind11;

namespace freecover::bindings {

namespace {

/// `obj` as a float64 numpy array of `ndim` dimensions; throws InvalidInputError naming `what`.
py::array_t<double, py::array::c_style> numeric_array(const py::handle& obj, int ndim, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw InvalidInputError(std::string(what) + " must be an array of numbers");
  if (a.ndim() != ndim)
    throw InvalidInputError(std::string(what) + " must be " + std::to_string(ndim) + "-dimensional, got " +
                            std::to_string(a.ndim()) + " dimensions");
  return a;
}

Eigen::VectorXd joint_vector(const RobotModel& robot, const py::handle& obj, const char* what) {
  const auto a = numeric_array(obj, 1, what);
  return checked_vector(Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0)), robot.dof(), what);
}

Eigen::Isometry3d pose(const py::handle& obj, const char* what) {
  const auto a = numeric_array(obj, 2, what);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return to_isometry(Eigen::Map<const RowMajor>(a.data(), a.shape(0), a.shape(1)), what);
}

IkMode ik_mode(const std::string& name) {
  if (name == "full") return IkMode::Full;
  if (name == "free_tool_z") return IkMode::FreeToolZ;
  if (name == "tool_z_cone") return IkMode::ToolZCone;
  throw InvalidInputError("IK mode must be 'full', 'free_tool_z' or 'tool_z_cone', got '" + name + "'");
}

std::string repr(const RobotModel& robot) {
  return "RobotModel(name='" + robot.name() + "', base_link='" + robot.base_link() + "', tip_link='" +
         robot.tip_link() + "', dof=" + std::to_string(robot.dof()) + ")";
}

std::string repr(const IkResult& r) {
  std::ostringstream text;
  text << "IkResult(success=" << (r.success ? "True" : "False") << ", position_error=" << r.position_error
       << ", orientation_error=" << r.orientation_error << ", iterations=" << r.iterations;
  if (!r.success) text << ", reason='" << r.reason << "'";
  text << ")";
  return text.str();
}

}  // namespace

void bind_robot(py::module_& m) {
  m.attr("DEFAULT_ACCELERATION_PER_VELOCITY") = kDefaultAccelerationPerVelocity;
  m.attr("DEFAULT_JERK_PER_ACCELERATION") = kDefaultJerkPerAcceleration;
  py::class_<JointLimits>(m, "JointLimits",
                          "Per-joint limits (rad or m, rad/s, rad/s^2, rad/s^3); a limit not given is +/-inf.")
      .def(py::init<>())
      .def_readwrite("lower", &JointLimits::lower)
      .def_readwrite("upper", &JointLimits::upper)
      .def_readwrite("velocity", &JointLimits::velocity)
      .def_readwrite("acceleration", &JointLimits::acceleration)
      .def_readwrite("jerk", &JointLimits::jerk)
      .def("__repr__", [](const JointLimits& l) { return "JointLimits(dof=" + std::to_string(l.lower.size()) + ")"; });

  py::class_<IkResult>(m, "IkResult", "Outcome of RobotModel.ik(); on failure q is the best found and reason says why.")
      .def_readonly("success", &IkResult::success)
      .def_readonly("q", &IkResult::q)
      .def_readonly("reason", &IkResult::reason)
      .def_readonly("position_error", &IkResult::position_error, "m")
      .def_readonly("orientation_error", &IkResult::orientation_error, "rad")
      .def_readonly("iterations", &IkResult::iterations)
      .def("__repr__", [](const IkResult& r) { return repr(r); });

  py::class_<RobotModel>(m, "RobotModel", "A serial arm base_link -> tip_link: limits, forward kinematics, Jacobian, IK.")
      .def_static("builtin", &RobotModel::builtin, py::arg("name"),
                  "A shipped model: 'panda' (datasheet) or 'panda_paper' (the paper's link lengths).")
      .def_static("builtin_names", &RobotModel::builtin_names)
      .def_static(
          "from_urdf",
          [](const std::filesystem::path& path, const std::string& base_link, const std::string& tip_link) {
            return RobotModel::from_urdf_file(path.string(), base_link, tip_link);
          },
          py::arg("path"), py::arg("base_link"), py::arg("tip_link"))
      .def_static("from_urdf_string", &RobotModel::from_urdf_string, py::arg("xml"), py::arg("base_link"),
                  py::arg("tip_link"))
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("base_link", &RobotModel::base_link)
      .def_property_readonly("tip_link", &RobotModel::tip_link)
      .def_property_readonly("dof", &RobotModel::dof)
      .def_property_readonly("joint_names", &RobotModel::joint_names)
      .def_property(
          "limits", [](const RobotModel& r) { return r.limits(); }, &RobotModel::set_limits,
          "A copy of the limits; assign a JointLimits to replace them.")
      .def("with_limits", &RobotModel::with_limits, py::arg("limits"),
           "A copy with these JointLimits (validated: N entries, lower <= upper, rates finite and > 0).")
      .def("with_scaled_limits", &RobotModel::with_scaled_limits, py::arg("velocity") = 1.0,
           py::arg("acceleration") = 1.0, py::arg("jerk") = 1.0,
           "A copy whose velocity, acceleration and jerk limits are multiplied by these factors (> 0).")
      .def_property_readonly("default_acceleration", &RobotModel::default_acceleration,
                             "Per joint, True where the acceleration limit is freecover's default (URDF has none).")
      .def_property_readonly("default_jerk", &RobotModel::default_jerk,
                             "Per joint, True where the jerk limit is freecover's default (URDF has none).")
      .def_property_readonly("limit_warnings", &RobotModel::limit_warnings,
                             "One line per rate whose limits are defaults, naming the joints and the rule.")
      .def(
          "within_limits",
          [](const RobotModel& r, const py::handle& q, double tolerance) {
            return r.within_limits(joint_vector(r, q, "q"), tolerance);
          },
          py::arg("q"), py::arg("tolerance") = 0.0)
      .def(
          "fk", [](const RobotModel& r, const py::handle& q) { return from_isometry(r.fk(joint_vector(r, q, "q"))); },
          py::arg("q"), "4x4 pose of the tip link in the base frame.")
      .def(
          "joint_frames",
          [](const RobotModel& r, const py::handle& q) {
            std::vector<Eigen::Matrix4d> frames;
            for (const Eigen::Isometry3d& f : r.joint_frames(joint_vector(r, q, "q"))) frames.push_back(from_isometry(f));
            return frames;
          },
          py::arg("q"), "4x4 poses (base frame) of each movable joint's child link, then the tip.")
      .def(
          "jacobian",
          [](const RobotModel& r, const py::handle& q) {
            return Eigen::MatrixXd(r.jacobian(joint_vector(r, q, "q")));
          },
          py::arg("q"), "6xN geometric Jacobian of the tip origin, base frame, linear rows first.")
      .def(
          "ik",
          [](const RobotModel& r, const py::handle& target, const py::handle& seed, const std::string& mode,
             double cone_angle, const py::object& tool, int max_iterations, double position_tolerance,
             double orientation_tolerance) {
            IkOptions options;
            options.mode = ik_mode(mode);
            options.cone_angle = cone_angle;
            if (!tool.is_none()) options.tool = pose(tool, "tool");
            options.max_iterations = max_iterations;
            options.position_tolerance = position_tolerance;
            options.orientation_tolerance = orientation_tolerance;
            return solve_ik(r, pose(target, "target"), joint_vector(r, seed, "seed"), options);
          },
          py::arg("target"), py::arg("seed"), py::arg("mode") = "full", py::arg("cone_angle") = 0.0,
          py::arg("tool") = py::none(), py::arg("max_iterations") = 100, py::arg("position_tolerance") = 1e-7,
          py::arg("orientation_tolerance") = 1e-6,
          "Joint-limit-respecting IK for the TCP pose target (4x4, base frame; TCP = fk(q) @ tool) from seed; "
          "mode 'full', 'free_tool_z' or 'tool_z_cone' (cone_angle in rad).")
      .def("__repr__", [](const RobotModel& r) { return repr(r); });
}

}  // namespace freecover::bindings
