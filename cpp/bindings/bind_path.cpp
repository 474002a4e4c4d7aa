#include "bindings.hpp"

namespace py = pybind11;

namespace freecover::bindings {

void bind_path(py::module_& m) { (void)m; }

}  // namespace freecover::bindings
