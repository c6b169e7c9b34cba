// The Python module `ringjump`: simulate scenes (one, or many in parallel without the GIL),
// build shapes, optimise and calibrate, with the command line's problem files and messages.
#include <pybind11/pybind11.h>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/version.hpp>

#include "bindings.hpp"

PYBIND11_MODULE(ringjump, m) {
    namespace py = pybind11;
    using namespace ringjump;
    m.doc() = "ringjump: simulate, optimise and calibrate the jump of an elastic ring "
              "(Matsuyama and Hirai's particle model).";
    m.attr("__version__") = version();  // the same as `ringjump --version`
    py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
    py::register_exception<IoError>(m, "OutputError", PyExc_OSError);
    python::bind_simulate(m);
    python::bind_optimize(m);
    python::bind_sensitivity(m);
    python::bind_calibrate(m);
}
