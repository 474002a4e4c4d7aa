#include "bindings.hpp"

#include <freecover/error.hpp>

namespace py = pybind11;

namespace freecover::bindings {

void bind_errors(py::module_& m) {
  auto base = py::register_exception<Error>(m, "Error", PyExc_RuntimeError);
  py::register_exception<InvalidInputError>(m, "InvalidInputError", base.ptr());
  py::register_exception<MeshError>(m, "MeshError", base.ptr());
  py::register_exception<RobotModelError>(m, "RobotModelError", base.ptr());
  // A Python value of the wrong type (a float where an enum or matrix goes) is a TypeError, as
  // Python code expects, not pybind11's bare RuntimeError.
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const py::cast_error& e) {
      PyErr_SetString(PyExc_TypeError, e.what());
    }
  });
}

}  // namespace freecover::bindings

PYBIND11_MODULE(_core, m) {
  using namespace freecover::bindings;
  m.doc() = "freecover C++ core: coverage path planning on 3D freeform surfaces";
  m.attr("__version__") = FREECOVER_VERSION;
  bind_errors(m);
  bind_geometry(m);
  bind_robot(m);
  bind_surface(m);
  bind_feasibility(m);
  bind_pattern(m);
  bind_path(m);
  bind_collision(m);
  bind_coat(m);
  bind_planner(m);
}
