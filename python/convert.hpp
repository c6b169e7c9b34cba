// Python <-> the library's values for the module: JSON, measured columns, arrays, the ring and
// constants keywords, and the checks shared by its functions.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>  // in every file of the module: one caster for each std:: type

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/points.hpp>

namespace ringjump::python {

namespace py = pybind11;

// nlohmann JSON (ordered or not) to Python objects, through the json module: exact for numbers
// and strings.
template <class Json>
py::object to_python(const Json& j) {
    return py::module_::import("json").attr("loads")(j.dump());
}

// A Python dict (or list, number, string) as JSON, read as strictly as a file: InputError naming
// `where` for what JSON cannot hold (numpy scalars are taken as their Python values).
nlohmann::json json_from_python(const py::handle& value, const std::string& where);

// Measured heights given as columns (a dict of sequences, a DataFrame) as the text of a data file,
// so that they are read and checked exactly as a file is (optim::parse_measurements).
std::string columns_as_csv(const py::object& data);

// Particle coordinates as an (N, 2) array.
py::array_t<double> points_array(const Points& x);

// ring=: a preset, an embedded example ring or a ring file by name, or a dict of a "ring" section.
RingDescription ring_argument(const py::handle& value);

// The constants of a call: the paper's, under a constants file's (constants='FIT.json', as
// --constants), under the shape's own ring (`problem_ring`), under the call's ring (ring= a
// preset, a ring file or a dict, then diameter=, mass=, ... over it), under keyword overrides
// named as on the command line.
ChosenConstants constants_from(const py::dict& kw, const RingDescription& problem_ring = {});

// threads=: InputError unless 0 (all cores) or more.
void require_threads(int threads);

// The library's UnstableError, from `run`, as Python's RuntimeError("unstable: ...").
template <class Run>
auto unstable_as_runtime_error(Run run) {
    try {
        return run();
    } catch (const UnstableError& e) {
        throw std::runtime_error(std::string("unstable: ") + e.what());
    }
}

// OpenMP's thread count for the calls of one Python function (0: left as it is), put back
// when it returns: the interpreter's other calls keep theirs.
class ThreadCount {
public:
    explicit ThreadCount(int threads);
    ~ThreadCount();
    ThreadCount(const ThreadCount&) = delete;
    ThreadCount& operator=(const ThreadCount&) = delete;

private:
    int before_;
};

}  // namespace ringjump::python
