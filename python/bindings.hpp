// The module's functions by topic, each file's bind_NAME defining its part of `ringjump`.
#pragma once

#include <pybind11/pybind11.h>

namespace ringjump::python {

void bind_simulate(pybind11::module_& m);     // simulate, simulate_many, shape
void bind_optimize(pybind11::module_& m);     // optimize
void bind_sensitivity(pybind11::module_& m);  // sensitivity
void bind_calibrate(pybind11::module_& m);    // predict, calibrate

}  // namespace ringjump::python
