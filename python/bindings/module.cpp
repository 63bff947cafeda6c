// emff._core: the library's own types for Python (the package python/emff re-exports them; docs/python.md).
#include "bindings.hpp"
#include "emff/version.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "emff's C++ library: scenarios, trim, linearization, LQR design, closed-loop and formation runs, "
      "ensembles and coil sizing (import emff, not this module)";
  m.attr("__version__") = emff::kVersion;
  emff::python::bind_errors(m);
  emff::python::bind_scenarios(m);
  emff::python::bind_analysis(m);
  emff::python::bind_simulation(m);
  emff::python::bind_ensembles(m);
  emff::python::bind_formations(m);
}
