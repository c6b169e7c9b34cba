// The module's simulate(), simulate_many() (in parallel, the GIL released) and shape().
#include <omp.h>

#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

#include "bindings.hpp"
#include "convert.hpp"
#include "job.hpp"

namespace ringjump::python {

namespace {

const char* const simulate_doc = R"(Simulates one jump and returns its outcome as a dict (the keys of `ringjump simulate --json`,
with apex_height_m, takeoff_time_s, conversion, ...). Needs numpy only for arrays in or out.

shape: 'oval', a preset ('cap', 'cup', 'peanut', 'dish'), a shape file (.json or .csv), a
    profile dict ({'basis': 'fourier', 'cosines': [-1, 0.2], 'sines': [0, 0]}: a problem file's
    "shape"), a whole shape problem dict ({'shape': {...}, 'validity': {...}}), or an (N, 2)
    numpy array of particle coordinates in metres, counterclockwise.
level / energy: the paper's level 1, 2, 3 or a stored energy in J (not for coordinates).
particles: N for shapes built from a profile; dt: time step [s] (default: 1.5e-5 s, less for a
    nearly undamped ring, as the command line); full: no shortcuts. self_contact: False to let
    the strip pass through itself (as --no-self-contact).
record: also return 'series' (numpy arrays against time), 'frames_m' (frames x N x 2) and
    'initial_coordinates_m'; implies full.
resample: coordinates (a .csv file or an array) are an outline of any spacing, direction and
    point count, resampled to `particles` (default 64) at equal arc length (as --resample); the
    result's 'resample' says how (largest distance from the outline, stored energy, scale, ...).
units: of the coordinates, 'm' or 'mm'. smooth: with resample, a Gaussian width [m] over arc
    length for a noisy trace (as --smooth).
constants: a constants file (calibrate --save, or by hand), as --constants.
ring: the ring, as --ring: a preset ('paper'), a ring file (.json) or a dict of a "ring" section;
    diameter (m), mass (kg), flexural_rigidity (N m^2), or youngs_modulus (Pa) with width and
    thickness (m), thickness, yield_strain or yield_stress (Pa) over it, as the command line's
    --diameter, ... (a shape file's own "ring" is under them). segments, payloads: a non-uniform
    ring's, as in a "ring" section: [{'from': 0.45, 'to': 0.55, 'rigidity_factor': 4,
    'mass_factor': 2}], [{'at': 0.5, 'mass_kg': 0.002}] (arc positions as fractions of the
    circumference from particle 0).
Further keywords override constants, each a row of ringjump.constants(): )";
const char* const simulate_doc_end = R"(.
Raises InputError (a ValueError) with the command line's message for bad input, RuntimeError if unstable.)";

const char* const simulate_many_doc = R"(Simulates a list of scenes in parallel (OpenMP, the GIL released) and returns their outcomes
in order. Each scene is a dict of simulate()'s arguments, e.g. {'shape': 'dish', 'level': 3}.
threads: 0 for all cores. The same numbers on any thread count.
errors: 'raise' (default) raises the first failing scene's error, naming it ('scenes[3]: ...');
'return' runs every scene that can run and puts, in place of each one that cannot, a dict
{'scene': index, 'error': 'InputError' or 'RuntimeError' (unstable), 'message': ...}.)";

const char* const shape_doc = R"(Builds a shape from a curvature profile, the dict a problem file's "shape" holds, e.g.
{'basis': 'fourier', 'cosines': [-1, 0.2], 'sines': [0, 0]}, at a level or energy; returns its
coordinates (N x 2, on the ground) and its validity numbers (valid, problems, self_clearance_m,
strain_margin, stand_offset_m, ...). An invalid shape is returned with its numbers, not raised.)";

py::dict simulate_one(const py::object& shape, std::optional<int> level, std::optional<double> energy,
                      std::optional<int> particles, std::optional<double> dt, bool full, bool record,
                      bool self_contact, bool resample, const std::string& units,
                      std::optional<double> smooth, const py::kwargs& constants) {
    Job job = make_job(shape, level, energy, particles, dt, full, record, self_contact,
                       OutlineKeywords{resample, units, smooth}, constants);
    {
        py::gil_scoped_release release;
        run(job);
    }
    return result(job);
}

// A scene's error, kept with its kind: with errors='return' it becomes that scene's entry,
// otherwise the first is raised naming its scene.
struct Failure {
    std::string kind, message;
};

[[noreturn]] void raise(const Failure& failure) {
    if (failure.kind == "InputError") throw InputError(failure.message);
    throw std::runtime_error(failure.message);
}

// simulate_many()'s scenes: each one's job, or its failure.
struct Batch {
    std::vector<std::optional<Job>> jobs;
    std::vector<std::optional<Failure>> failures;
};

// A keyword's value of the type asked for, or InputError naming the scene and the key.
template <class T>
T scene_value(const py::handle& value, std::size_t scene, const std::string& key) {
    try {
        return value.cast<T>();
    } catch (const py::cast_error&) {
        throw InputError("scenes[" + std::to_string(scene) + "]." + key + ": " +
                         std::string(py::str(py::repr(value))) + " is not of the type expected");
    }
}

// Scene `i`, a dict of simulate()'s arguments, as its job.
Job scene_job(const py::handle& h, std::size_t i) {
    if (!py::isinstance<py::dict>(h)) throw InputError("expected a dict of simulate()'s arguments");
    py::dict constants;
    std::optional<int> level, particles;
    std::optional<double> energy, dt;
    bool full = false, self_contact = true;
    OutlineKeywords outline;
    py::object shape = py::str("oval");
    for (const auto& [k, v] : h.cast<py::dict>()) {
        const std::string key = py::str(k);
        if (key == "shape") shape = py::reinterpret_borrow<py::object>(v);
        else if (key == "level") level = scene_value<int>(v, i, key);
        else if (key == "energy") energy = scene_value<double>(v, i, key);
        else if (key == "particles") particles = scene_value<int>(v, i, key);
        else if (key == "dt") dt = scene_value<double>(v, i, key);
        else if (key == "full") full = scene_value<bool>(v, i, key);
        else if (key == "self_contact") self_contact = scene_value<bool>(v, i, key);
        else if (key == "resample") outline.resample = scene_value<bool>(v, i, key);
        else if (key == "units") outline.units = scene_value<std::string>(v, i, key);
        else if (key == "smooth") outline.smooth_m = scene_value<double>(v, i, key);
        else constants[k] = v;
    }
    return make_job(shape, level, energy, particles, dt, full, false, self_contact, outline, constants);
}

// Every scene's job or failure; with `raise_first`, the first failure raised.
Batch read_scenes(const py::list& scenes, bool raise_first) {
    Batch batch;
    std::size_t i = 0;
    for (const py::handle& h : scenes) {
        batch.failures.emplace_back();
        batch.jobs.emplace_back();
        const std::string prefix = "scenes[" + std::to_string(i) + "]";
        try {
            batch.jobs.back() = scene_job(h, i);
        } catch (const InputError& e) {
            const std::string what = e.what();
            batch.failures.back() = Failure{"InputError", what.rfind(prefix, 0) == 0 ? what : prefix + ": " + what};
        } catch (const py::cast_error&) {
            batch.failures.back() = Failure{"InputError", prefix + ": a constant is not a number"};
        }
        if (batch.failures.back() && raise_first) raise(*batch.failures.back());
        ++i;
    }
    return batch;
}

// Runs the jobs in parallel, the GIL released, and keeps each one's failure; with
// `raise_first`, the first raised.
void run_scenes(Batch& batch, int threads, bool raise_first) {
    // No exception may leave the parallel loop (it would end the interpreter): each
    // scene's is kept and dealt with after the loop.
    std::vector<std::exception_ptr> thrown(batch.jobs.size());
    {
        py::gil_scoped_release release;
        const int count = static_cast<int>(batch.jobs.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? capped_threads(threads) : omp_get_max_threads())
        for (int i = 0; i < count; ++i) {
            if (!batch.jobs[i]) continue;
            try {
                run(*batch.jobs[i]);
            } catch (...) {
                thrown[i] = std::current_exception();
            }
        }
    }
    for (std::size_t i = 0; i < batch.jobs.size(); ++i) {
        const std::string prefix = "scenes[" + std::to_string(i) + "]: ";
        std::optional<Failure>& failure = batch.failures[i];
        if (thrown[i]) {
            try {
                std::rethrow_exception(thrown[i]);
            } catch (const InputError& e) {
                failure = Failure{"InputError", prefix + e.what()};
            } catch (const std::exception& e) {
                failure = Failure{"RuntimeError", prefix + e.what()};
            }
        } else if (batch.jobs[i] && batch.jobs[i]->outcome.status != RunStatus::ok) {
            failure = Failure{"RuntimeError", prefix + "unstable: " + batch.jobs[i]->outcome.message};
        }
        if (failure && raise_first) raise(*failure);
    }
}

py::list simulate_many(const py::list& scenes, int threads, const std::string& errors) {
    if (errors != "raise" && errors != "return")
        throw InputError("errors '" + errors + "': expected 'raise' or 'return'");
    require_threads(threads);
    Batch batch = read_scenes(scenes, errors == "raise");
    run_scenes(batch, threads, errors == "raise");
    py::list out;
    for (std::size_t i = 0; i < batch.jobs.size(); ++i) {
        if (const std::optional<Failure>& failure = batch.failures[i]) {
            py::dict entry;
            entry["scene"] = i;
            entry["error"] = failure->kind;
            entry["message"] = failure->message;
            out.append(entry);
        } else {
            out.append(result(*batch.jobs[i]));
        }
    }
    return out;
}

py::dict shape_of(const py::dict& profile, std::optional<int> level, std::optional<double> energy, int particles) {
    nlohmann::json document;
    const std::string text = py::module_::import("json").attr("dumps")(profile).cast<std::string>();
    document["shape"] = parse_json_strict(text, "shape(): profile");
    document["particles"] = particles;
    const ShapeProblem problem = parse_shape_problem(document, "shape()");
    ShapeSpec spec = problem.spec;
    if (level && energy) throw InputError("give an energy or a level, not both");
    spec.stored_energy_J = energy ? *energy : level_energy(level.value_or(3));
    const Model model = make_model(PhysicalConstants{}, particles);
    const ShapeResult built = build_shape(model, spec);
    const ShapeValidity& v = built.validity;
    py::dict d;
    d["coordinates_m"] = points_array(built.position);
    d["valid"] = v.valid();
    d["problems"] = v.problems();
    d["closure_gap_m"] = v.closure_gap_m;
    d["self_clearance_m"] = v.self_clearance_m;
    d["strain_margin"] = v.strain_margin;
    d["max_strain"] = v.max_strain;
    d["stand_offset_m"] = v.stand_offset_m;
    d["rotated"] = v.rotated;
    return d;
}

}  // namespace

// The constants' keywords as the table lists them (model.hpp, user_constants): name [unit].
std::string constant_keywords() {
    std::string out;
    for (const UserConstant& row : user_constants()) {
        if (!out.empty()) out += ", ";
        out += row.name;
        if (*row.unit) out += std::string(" [") + row.unit + "]";
    }
    return out;
}

// The table itself, a dict a row: name, flag, unit, default, valid, description.
py::list constants_table() {
    py::list rows;
    for (const UserConstant& row : user_constants()) {
        py::dict d;
        d["name"] = row.name;
        d["flag"] = row.flag();
        d["unit"] = row.unit;
        d["default"] = row.default_value();
        d["valid"] = row.rule();
        d["description"] = row.description;
        rows.append(d);
    }
    return rows;
}

void bind_simulate(py::module_& m) {
    // The docstring must outlive the module's definitions: pybind11 keeps the pointer.
    static const std::string simulate_doc_full = simulate_doc + constant_keywords() + simulate_doc_end;
    m.def("simulate", &simulate_one, py::arg("shape"), py::kw_only(), py::arg("level") = py::none(),
          py::arg("energy") = py::none(), py::arg("particles") = py::none(), py::arg("dt") = py::none(),
          py::arg("full") = false, py::arg("record") = false, py::arg("self_contact") = true,
          py::arg("resample") = false, py::arg("units") = "m", py::arg("smooth") = py::none(), simulate_doc_full.c_str());
    m.def("simulate_many", &simulate_many, py::arg("scenes"), py::arg("threads") = 0,
          py::arg("errors") = "raise", simulate_many_doc);
    m.def("shape", &shape_of, py::arg("profile"), py::kw_only(), py::arg("level") = py::none(),
          py::arg("energy") = py::none(), py::arg("particles") = 64, shape_doc);
    m.def("constants", &constants_table,
          "The constants a user sets (the keywords of simulate() and the others, the keys of a constants "
          "file, the flags of the command line): a list of dicts name, flag, unit, default, valid, "
          "description.");
}

}  // namespace ringjump::python
