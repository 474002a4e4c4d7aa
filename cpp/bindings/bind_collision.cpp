#include "bindings.hpp"
#include "conversions.hpp"

#include <freecover/collision/collision_world.hpp>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace freecover::bindings {

void bind_collision(py::module_& m) {
  py::class_<CollisionShape>(m, "CollisionShape", "a collision shape in its own frame, m; cylinders and capsules along z, centred")
      .def_static("box", &CollisionShape::make_box, py::arg("size"))
      .def_static("sphere", &CollisionShape::make_sphere, py::arg("radius"))
      .def_static("cylinder", &CollisionShape::make_cylinder, py::arg("radius"), py::arg("length"))
      .def_static("capsule", &CollisionShape::make_capsule, py::arg("radius"), py::arg("length"))
      .def_static("mesh", &CollisionShape::make_mesh, py::arg("vertices"), py::arg("faces"))
      .def_property_readonly("kind", [](const CollisionShape& s) { return std::string(to_string(s.kind)); })
      .def_readonly("size", &CollisionShape::box, "box: side lengths, m")
      .def_readonly("radius", &CollisionShape::radius, "m")
      .def_readonly("length", &CollisionShape::length, "m")
      .def_readonly("vertices", &CollisionShape::vertices)
      .def_readonly("faces", &CollisionShape::faces)
      .def("__repr__", [](const CollisionShape& s) { return "<CollisionShape " + std::string(to_string(s.kind)) + ">"; });

  py::class_<CollisionBody>(m, "CollisionBody", "a named shape at a pose in its parent frame (tip link or world)")
      .def(py::init([](const std::string& name, const CollisionShape& shape, const Eigen::MatrixXd& pose) {
             return CollisionBody{name, shape, to_isometry(pose, "pose")};
           }),
           py::arg("name"), py::arg("shape"), py::arg("pose") = Eigen::MatrixXd::Identity(4, 4))
      .def_readonly("name", &CollisionBody::name)
      .def_readonly("shape", &CollisionBody::shape)
      .def_property_readonly("pose", [](const CollisionBody& b) { return from_isometry(b.pose); })
      .def("__repr__", [](const CollisionBody& b) { return "<CollisionBody " + b.name + " " + to_string(b.shape.kind) + ">"; });

  py::class_<CollisionOptions>(m, "CollisionOptions", "job key collision, plus cell.obstacles and robot.tool_body")
      .def(py::init<>())
      .def_readwrite("enabled", &CollisionOptions::enabled)
      .def_readwrite("clearance", &CollisionOptions::clearance, "m, least tool-to-part distance")
      .def_readwrite("self", &CollisionOptions::self)
      .def_readwrite("allowed_pairs", &CollisionOptions::allowed_pairs, "pairs of body or link names never checked")
      .def_readwrite("margin", &CollisionOptions::margin, "m, Stage B's margin; 0 = derived from the joint step")
      .def_readwrite("tool_body", &CollisionOptions::tool_body, "in the tip frame, or None")
      .def_readwrite("obstacles", &CollisionOptions::obstacles, "world frame")
      .def_readwrite("urdf_dir", &CollisionOptions::urdf_dir)
      .def_readwrite("package_dirs", &CollisionOptions::package_dirs);

  py::class_<CollisionCheck>(m, "CollisionCheck", "one query: the worst (or nearest) pair and its distance, m")
      .def_readonly("colliding", &CollisionCheck::colliding)
      .def_readonly("body_a", &CollisionCheck::body_a)
      .def_readonly("body_b", &CollisionCheck::body_b)
      .def_readonly("distance", &CollisionCheck::distance, "m, negative = penetration depth")
      .def_readonly("threshold", &CollisionCheck::threshold, "m")
      .def("__repr__", [](const CollisionCheck& c) {
        return "<CollisionCheck " + std::string(c.colliding ? "colliding " : "free ") + c.body_a + " " + c.body_b + " " +
               std::to_string(c.distance) + " m>";
      });

  py::class_<CollisionWorld>(m, "CollisionWorld", "arm, tool body, part (world frame) and obstacles; built once per plan")
      .def(py::init<const RobotModel&, const Vertices&, const Faces&, const CollisionOptions&>(), py::arg("robot"),
           py::arg("part_vertices"), py::arg("part_faces"), py::arg("options"))
      .def("check", &CollisionWorld::check, py::arg("q"), py::arg("margin") = 0.0)
      .def("closest", &CollisionWorld::closest, py::arg("q"))
      .def("owner_of", &CollisionWorld::owner_of, py::arg("body"))
      .def_property_readonly("body_names", &CollisionWorld::body_names)
      .def_property_readonly("checked_pairs", &CollisionWorld::checked_pairs);
}

}  // namespace freecover::bindings
