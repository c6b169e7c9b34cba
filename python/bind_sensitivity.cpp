// The module's sensitivity(): `ringjump sensitivity` on a study, with its runs as numpy arrays.
#include <pybind11/numpy.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/optim/sensitivity/sensitivity.hpp>
#include <ringjump/sim/model/errors.hpp>

#include "bindings.hpp"
#include "convert.hpp"

namespace ringjump::python {

namespace {

const char* const sensitivity_doc = R"(Runs `ringjump sensitivity` on a study: an embedded name (study-dish-sweep, ...), a study file,
or the study as a dict (what a study file holds). threads: 0 for all cores; the same numbers on
any thread count. constants: a constants file for the nominal point (as --constants; a
parameter may then take its range from the fit's posterior, {'name': 'b_bend', 'sigmas': 2}). Returns the analysis (the keys of the command's JSON) with the runs as numpy
arrays: X (runs x parameters, the design's values) and Y (the apex heights, NaN for a failed run).)";

// An embedded study name, a study file, or the study as a dict; `constants` as --constants.
optim::Study read_study(const py::object& study_arg, const std::optional<std::string>& constants) {
    if (!py::isinstance<py::dict>(study_arg))
        return optim::load_study(py::str(study_arg).cast<std::string>(), constants.value_or(""));
    nlohmann::json document = json_from_python(study_arg, "study");
    if (constants) {
        if (document.contains("constants"))
            throw InputError("study: it names its own \"constants\"; drop constants= or the key");
        document["constants"] = *constants;
    }
    return optim::parse_study(document, "study");
}

py::dict sensitivity(const py::object& study_arg, int threads, const std::optional<std::string>& constants) {
    const optim::Study study = read_study(study_arg, constants);
    require_threads(threads);
    optim::validate_scene(study);
    std::vector<optim::StudyRow> rows;
    {
        py::gil_scoped_release release;
        const ThreadCount scope(threads);
        rows = optim::run_shard(study, 0, 1, false);
    }
    unstable_as_runtime_error([&] { optim::require_some_run(rows, study.name); });
    py::dict d = to_python(optim::analyse(study, rows));
    // The runs themselves, as SALib's X and Y: the design's values (runs x parameters)
    // and the apex heights (NaN where a run failed).
    const auto runs = static_cast<py::ssize_t>(rows.size());
    const auto k = static_cast<py::ssize_t>(study.parameters.size());
    py::array_t<double> x({runs, k}), y(runs);
    auto xm = x.mutable_unchecked<2>();
    auto ym = y.mutable_unchecked<1>();
    for (py::ssize_t r = 0; r < runs; ++r) {
        for (py::ssize_t p = 0; p < k; ++p) xm(r, p) = rows[r].values(p);
        ym(r) = rows[r].outputs.ok ? rows[r].outputs.apex_height_m : std::nan("");
    }
    d["X"] = x;
    d["Y"] = y;
    return d;
}

}  // namespace

void bind_sensitivity(py::module_& m) {
    m.def("sensitivity", &sensitivity, py::arg("study"), py::arg("threads") = 0,
          py::arg("constants") = py::none(), sensitivity_doc);
}

}  // namespace ringjump::python
