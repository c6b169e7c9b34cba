// The Python module `ringjump`: simulate scenes (one, or many in parallel without the GIL),
// build shapes, optimise and calibrate, with the command line's problem files and messages.

#include <omp.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/optim/calibrate/calibration.hpp>
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/optim/search/objective.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/optim/search/search.hpp>
#include <ringjump/optim/sensitivity/sensitivity.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/model/version.hpp>
#include <ringjump/sim/io/reports.hpp>

namespace py = pybind11;
using namespace ringjump;

namespace {

// nlohmann JSON (ordered or not) to Python objects, through the json module: exact for numbers
// and strings.
template <class Json>
py::object to_python(const Json& j) {
    return py::module_::import("json").attr("loads")(j.dump());
}

// A Python dict (or list, number, string) as JSON, read as strictly as a file: InputError naming
// `where` for what JSON cannot hold (numpy scalars are taken as their Python values).
nlohmann::json json_from_python(const py::handle& value, const std::string& where) {
    std::string text;
    try {
        // numpy arrays and scalars become lists and numbers; anything else is refused.
        const py::cpp_function as_python([](const py::object& o) -> py::object {
            if (py::hasattr(o, "tolist")) return o.attr("tolist")();
            throw py::type_error(std::string(py::str(py::type::of(o).attr("__name__"))) + " is not JSON");
        });
        text = py::module_::import("json").attr("dumps")(value, py::arg("default") = as_python,
                                                         py::arg("allow_nan") = false).cast<std::string>();
    } catch (const py::error_already_set& e) {
        throw InputError(where + ": cannot be read as JSON: " + std::string(e.what()));
    }
    return parse_json_strict(text, where);
}

// Measured heights given as columns (a dict of sequences, a DataFrame) as the text of a data file,
// so that they are read and checked exactly as a file is (optim::parse_measurements).
std::string columns_as_csv(const py::object& data) {
    if (!py::hasattr(data, "items"))
        throw InputError("data: expected None, a CSV file, or columns (a dict of sequences or a DataFrame)");
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> cells;
    std::size_t length = 0;
    for (const py::handle& item : data.attr("items")()) {
        const py::tuple pair = item.cast<py::tuple>();
        const std::string name = py::str(pair[0]);
        if (name.find_first_of(",\"\n\r") != std::string::npos)
            throw InputError("data: column name '" + name + "' holds a comma, quote or line break");
        std::vector<std::string> column;
        for (const py::handle& value : py::iter(pair[1])) {
            std::string cell;
            if (value.is_none()) cell = "";
            else if (py::isinstance<py::str>(value)) cell = value.cast<std::string>();
            else if (!py::isinstance<py::bool_>(value) && py::hasattr(value, "__index__"))
                cell = py::str(py::module_::import("operator").attr("index")(value));  // int, numpy int
            else {
                double number = 0;
                try {
                    number = value.cast<double>();
                } catch (const py::cast_error&) {
                    throw InputError("data: column " + name + ": " + std::string(py::str(py::repr(value))) +
                                     " is not a number or a name");
                }
                // NaN is pandas' empty cell; a number keeps all its digits.
                cell = std::isnan(number) ? "" : std::string(py::str(py::repr(py::float_(number))));
            }
            if (cell.find_first_of(",\"\n\r") != std::string::npos)
                throw InputError("data: column " + name + ": '" + cell + "' holds a comma, quote or line break");
            column.push_back(cell);
        }
        if (!names.empty() && column.size() != length)
            throw InputError("data: column " + name + " has " + std::to_string(column.size()) +
                             " values, column " + names[0] + " " + std::to_string(length));
        length = column.size();
        names.push_back(name);
        cells.push_back(std::move(column));
    }
    if (names.empty()) throw InputError("data: no columns");
    std::string text;
    for (std::size_t c = 0; c < names.size(); ++c) text += (c ? "," : "") + names[c];
    text += "\n";
    for (std::size_t r = 0; r < length; ++r) {
        for (std::size_t c = 0; c < names.size(); ++c) text += (c ? "," : "") + cells[c][r];
        text += "\n";
    }
    return text;
}

py::array_t<double> points_array(const Points& x) {
    py::array_t<double> a({static_cast<py::ssize_t>(x.cols()), static_cast<py::ssize_t>(2)});
    auto m = a.mutable_unchecked<2>();
    for (Eigen::Index k = 0; k < x.cols(); ++k) m(k, 0) = x(0, k), m(k, 1) = x(1, k);
    return a;
}

// ring=: a preset, an embedded example ring or a ring file by name, or a dict of a "ring" section.
RingDescription ring_argument(const py::handle& value) {
    if (py::isinstance<py::str>(value)) return read_ring_argument(value.cast<std::string>());
    if (py::isinstance<py::dict>(value)) return parse_ring(json_from_python(value, "ring"), "ring=");
    throw InputError("ring: expected a preset name, a ring file (.json) or a dict");
}

// The ring's keywords: the command line's flags without their dashes (ring.hpp).
const std::map<std::string, std::optional<double> RingDescription::*>& ring_keywords() {
    static const std::map<std::string, std::optional<double> RingDescription::*> keywords = {
        {"diameter", &RingDescription::diameter_m},
        {"mass", &RingDescription::mass_kg},
        {"flexural_rigidity", &RingDescription::flexural_rigidity_Nm2},
        {"youngs_modulus", &RingDescription::youngs_modulus_Pa},
        {"width", &RingDescription::width_m},
        {"thickness", &RingDescription::thickness_m},
        {"yield_strain", &RingDescription::yield_strain},
        {"yield_stress", &RingDescription::yield_stress_Pa}};
    return keywords;
}

double number_keyword(const std::string& name, const py::handle& value) {
    try {
        return value.cast<double>();
    } catch (const py::cast_error&) {
        throw InputError(name + ": " + std::string(py::str(py::repr(value))) + " is not a number");
    }
}

// The constants of a call: the paper's, under a constants file's (constants='FIT.json', as
// --constants), under the shape's own ring (`problem_ring`), under the call's ring (ring= a
// preset, a ring file or a dict, then diameter=, mass=, ... over it), under keyword overrides
// named as on the command line.
ChosenConstants constants_from(const py::dict& kw, const RingDescription& problem_ring = {}) {
    std::string path;
    std::map<std::string, double> overrides;
    RingDescription ring, parts;
    for (const auto& [key, value] : kw) {
        const std::string name = py::str(key);
        if (name == "constants") {
            if (!py::isinstance<py::str>(value)) throw InputError("constants: expected the path of a constants file");
            path = value.cast<std::string>();
        } else if (name == "ring") {
            ring = ring_argument(value);
        } else if (name == "segments" || name == "payloads") {
            // A non-uniform ring's parts, as in a "ring" section (ring.hpp).
            const RingDescription given = parse_ring(nlohmann::json{{name, json_from_python(value, name)}}, name + "=");
            if (given.segments) parts.segments = given.segments;
            if (given.payloads) parts.payloads = given.payloads;
        } else if (const auto field = ring_keywords().find(name); field != ring_keywords().end()) {
            parts.*(field->second) = number_keyword(name, value);
        } else {
            overrides[name] = number_keyword(name, value);
        }
    }
    return choose_constants(path, overrides, problem_ring, ring_over(ring, parts));
}

// OpenMP's thread count for the calls of one Python function (0: left as it is), put back
// when it returns: the interpreter's other calls keep theirs.
class ThreadCount {
public:
    explicit ThreadCount(int threads) : before_(omp_get_max_threads()) {
        if (threads > 0) omp_set_num_threads(capped_threads(threads));
    }
    ~ThreadCount() { omp_set_num_threads(before_); }
    ThreadCount(const ThreadCount&) = delete;
    ThreadCount& operator=(const ThreadCount&) = delete;

private:
    int before_;
};

struct Job {
    Scene scene;
    RunOptions run;
    bool record = false;
    Outcome outcome;
    Recording recording;
};

// A scene from Python arguments: a name or file with a level or energy, or an (N, 2) array.
// How coordinates (a .csv file or an array) are taken: simulate()'s resample, units, smooth.
struct OutlineKeywords {
    bool resample = false;
    std::string units = "m";
    std::optional<double> smooth_m;
};

// The scene of an (N, 2) array of coordinates, checked in the words of Python's keywords, then
// built as a file of coordinates is.
Scene array_scene(const py::object& shape, const SceneRequest& request, const PhysicalConstants& constants) {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(shape);
    if (!a || a.ndim() != 2 || a.shape(1) != 2)
        throw InputError("shape: expected a name, a file, a profile dict, or an (N, 2) array of coordinates");
    if (request.level || request.energy_J)
        throw InputError("an array of coordinates fixes its own stored energy; drop the energy/level");
    (void)metres_per_unit(request.units, "units");  // before the size, as a file's
    const py::ssize_t limit = request.resample ? kMaxOutlinePoints : kMaxParticles;
    if (a.shape(0) > limit)
        throw InputError("the array has " + std::to_string(a.shape(0)) + " points, above the limit of " +
                         std::to_string(limit) + (request.resample ? "" : " particles (an outline: resample=True)"));
    Points raw(2, a.shape(0));
    for (py::ssize_t k = 0; k < a.shape(0); ++k) raw(0, k) = a.at(k, 0), raw(1, k) = a.at(k, 1);
    if (!request.resample) {
        // What a file's reader checks of its particles.
        if (request.smooth_m) throw InputError("smooth: applies to a resampled outline (resample=True)");
        if (a.shape(0) < 8) throw InputError("a ring needs at least 8 particles");
        for (py::ssize_t k = 0; k < a.shape(0); ++k)
            if (!std::isfinite(raw(0, k)) || !std::isfinite(raw(1, k)))
                throw InputError("the array: particle " + std::to_string(k) +
                                 " has a coordinate that is not a finite number");
    }
    return make_scene(raw, request, constants);
}

Job make_job(const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, std::optional<double> dt, bool full, bool record,
             bool self_contact, const OutlineKeywords& outline, const py::dict& constants) {
    Job job;
    SceneRequest request;
    request.level = level;
    request.energy_J = energy;
    request.particles = particles;
    request.resample = outline.resample;
    request.units = outline.units;
    request.smooth_m = outline.smooth_m;
    if (py::isinstance<py::dict>(shape)) {
        // A profile ({'basis': ...}, a problem file's "shape") or a whole shape problem
        // ({'shape': {...}, 'validity': {...}, 'ring': {...}, ...}), read as strictly as a file.
        nlohmann::json document = json_from_python(shape, "shape");
        if (!document.contains("shape")) document = nlohmann::json{{"shape", document}};
        request.shape = "the shape dict";
        const ShapeProblem problem = parse_shape_problem(document, "shape (dict)");
        const ChosenConstants call = constants_from(constants, problem.ring);
        request.shape_widths = call.shape_widths;
        job.scene = make_scene(problem, request, call.physical);
    } else if (py::isinstance<py::str>(shape)) {
        request.shape = shape.cast<std::string>();
        const ChosenConstants call = constants_from(constants, ring_of_shape(request.shape));
        request.shape_widths = call.shape_widths;
        job.scene = make_scene(request, call.physical);
    } else {
        request.shape = "the array";
        job.scene = array_scene(shape, request, constants_from(constants).physical);
    }
    job.run.dt_s = dt;
    job.run.full = full || record;
    job.run.self_contact = self_contact;
    job.record = record;
    return job;
}

void run(Job& job) { job.outcome = simulate(job.scene, job.run, job.record ? &job.recording : nullptr); }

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

py::dict result(const Job& job) {
    if (job.outcome.status != RunStatus::ok)
        throw std::runtime_error("unstable: " + job.outcome.message);
    py::dict d = to_python(outcome_json(job.outcome));
    if (job.scene.resample) d["resample"] = to_python(resample_json(*job.scene.resample));
    if (job.record) {
        const std::size_t n = job.recording.series.size();
        py::dict series;
        auto column = [&](const char* name, auto get) {
            py::array_t<double> a(static_cast<py::ssize_t>(n));
            auto m = a.mutable_unchecked<1>();
            for (std::size_t i = 0; i < n; ++i) m(static_cast<py::ssize_t>(i)) = get(job.recording.series[i]);
            series[name] = a;
        };
        column("time_s", [](const SeriesRow& r) { return r.time_s; });
        column("cog_height_m", [](const SeriesRow& r) { return r.cog_height_m; });
        column("cog_velocity_m_per_s", [](const SeriesRow& r) { return r.cog_velocity_m_per_s; });
        column("normal_force_N", [](const SeriesRow& r) { return r.normal_force_N; });
        column("impulse_Ns", [](const SeriesRow& r) { return r.impulse_Ns; });
        column("kinetic_J", [](const SeriesRow& r) { return r.energy.kinetic_J; });
        column("bending_J", [](const SeriesRow& r) { return r.energy.bending_J; });
        column("gravitational_J", [](const SeriesRow& r) { return r.energy.gravitational_J; });
        column("dissipated_J", [](const SeriesRow& r) { return r.dissipated.total(); });
        d["series"] = series;
        const std::size_t frames = job.recording.frames.size();
        const py::ssize_t particles = frames ? job.recording.frames[0].cols() : 0;
        py::array_t<double> f({static_cast<py::ssize_t>(frames), particles, static_cast<py::ssize_t>(2)});
        auto m = f.mutable_unchecked<3>();
        for (std::size_t i = 0; i < frames; ++i)
            for (py::ssize_t k = 0; k < particles; ++k)
                m(static_cast<py::ssize_t>(i), k, 0) = job.recording.frames[i](0, k),
                m(static_cast<py::ssize_t>(i), k, 1) = job.recording.frames[i](1, k);
        d["frames_m"] = f;
        d["frame_times_s"] = job.recording.frame_times_s;
        d["initial_coordinates_m"] = points_array(job.scene.initial_position);
    }
    return d;
}

}  // namespace

PYBIND11_MODULE(ringjump, m) {
    m.doc() = "ringjump: simulate, optimise and calibrate the jump of an elastic ring "
              "(Matsuyama and Hirai's particle model).";
    m.attr("__version__") = ringjump::version();  // the same as `ringjump --version`
    py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
    py::register_exception<IoError>(m, "OutputError", PyExc_OSError);

    m.def("simulate",
          [](const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, std::optional<double> dt, bool full, bool record,
             bool self_contact, bool resample, const std::string& units, std::optional<double> smooth,
             const py::kwargs& constants) {
              Job job = make_job(shape, level, energy, particles, dt, full, record, self_contact,
                                 OutlineKeywords{resample, units, smooth}, constants);
              {
                  py::gil_scoped_release release;
                  run(job);
              }
              return result(job);
          },
          py::arg("shape"), py::kw_only(), py::arg("level") = py::none(), py::arg("energy") = py::none(),
          py::arg("particles") = py::none(), py::arg("dt") = py::none(), py::arg("full") = false,
          py::arg("record") = false, py::arg("self_contact") = true, py::arg("resample") = false,
          py::arg("units") = "m", py::arg("smooth") = py::none(),
          R"(Simulates one jump and returns its outcome as a dict (the keys of `ringjump simulate --json`,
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
Further keywords override constants: k_bend, b_bend (at N = 64), k_ground, b_ground, mu_static, mu_kinetic.
Raises InputError (a ValueError) with the command line's message for bad input, RuntimeError if unstable.)");

    m.def("simulate_many",
          [](const py::list& scenes, int threads, const std::string& errors) {
              if (errors != "raise" && errors != "return")
                  throw InputError("errors '" + errors + "': expected 'raise' or 'return'");
              if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
              // Each scene's error, kept with its kind; with errors='return' it becomes that scene's
              // entry, otherwise the first is raised naming its scene.
              struct Failure {
                  std::string kind, message;
              };
              std::vector<std::optional<Job>> jobs;
              std::vector<std::optional<Failure>> failures;
              std::size_t index = 0;
              for (const py::handle& h : scenes) {
                  const std::size_t i = index++;
                  failures.emplace_back();
                  jobs.emplace_back();
                  try {
                      if (!py::isinstance<py::dict>(h))
                          throw InputError("expected a dict of simulate()'s arguments");
                      const py::dict d = h.cast<py::dict>();
                      py::dict constants;
                      std::optional<int> level, particles;
                      std::optional<double> energy;
                      std::optional<double> dt;
                      bool full = false, self_contact = true;
                      OutlineKeywords outline;
                      py::object shape = py::str("oval");
                      for (const auto& [k, v] : d) {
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
                      jobs.back() = make_job(shape, level, energy, particles, dt, full, false, self_contact,
                                             outline, constants);
                  } catch (const InputError& e) {
                      const std::string what = e.what();
                      const std::string prefix = "scenes[" + std::to_string(i) + "]";
                      failures.back() = Failure{"InputError", what.rfind(prefix, 0) == 0 ? what : prefix + ": " + what};
                  } catch (const py::cast_error&) {
                      failures.back() = Failure{"InputError", "scenes[" + std::to_string(i) + "]: a constant is not a number"};
                  }
                  if (failures.back() && errors == "raise") throw InputError(failures.back()->message);
              }
              // No exception may leave the parallel loop (it would end the interpreter): each
              // scene's is kept and dealt with after the loop.
              std::vector<std::exception_ptr> thrown(jobs.size());
              {
                  py::gil_scoped_release release;
                  const int count = static_cast<int>(jobs.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? capped_threads(threads) : omp_get_max_threads())
                  for (int i = 0; i < count; ++i) {
                      if (!jobs[i]) continue;
                      try {
                          run(*jobs[i]);
                      } catch (...) {
                          thrown[i] = std::current_exception();
                      }
                  }
              }
              for (std::size_t i = 0; i < jobs.size(); ++i) {
                  const std::string prefix = "scenes[" + std::to_string(i) + "]: ";
                  if (thrown[i]) {
                      try {
                          std::rethrow_exception(thrown[i]);
                      } catch (const InputError& e) {
                          failures[i] = Failure{"InputError", prefix + e.what()};
                      } catch (const std::exception& e) {
                          failures[i] = Failure{"RuntimeError", prefix + e.what()};
                      }
                  } else if (jobs[i] && jobs[i]->outcome.status != RunStatus::ok) {
                      failures[i] = Failure{"RuntimeError", prefix + "unstable: " + jobs[i]->outcome.message};
                  }
                  if (failures[i] && errors == "raise") {
                      if (failures[i]->kind == "InputError") throw InputError(failures[i]->message);
                      throw std::runtime_error(failures[i]->message);
                  }
              }
              py::list out;
              for (std::size_t i = 0; i < jobs.size(); ++i) {
                  if (failures[i]) {
                      py::dict entry;
                      entry["scene"] = i;
                      entry["error"] = failures[i]->kind;
                      entry["message"] = failures[i]->message;
                      out.append(entry);
                  } else {
                      out.append(result(*jobs[i]));
                  }
              }
              return out;
          },
          py::arg("scenes"), py::arg("threads") = 0, py::arg("errors") = "raise",
          R"(Simulates a list of scenes in parallel (OpenMP, the GIL released) and returns their outcomes
in order. Each scene is a dict of simulate()'s arguments, e.g. {'shape': 'dish', 'level': 3}.
threads: 0 for all cores. The same numbers on any thread count.
errors: 'raise' (default) raises the first failing scene's error, naming it ('scenes[3]: ...');
'return' runs every scene that can run and puts, in place of each one that cannot, a dict
{'scene': index, 'error': 'InputError' or 'RuntimeError' (unstable), 'message': ...}.)");

    m.def("shape",
          [](const py::dict& profile, std::optional<int> level, std::optional<double> energy, int particles) {
              nlohmann::json document;
              document["shape"] = parse_json_strict(py::module_::import("json").attr("dumps")(profile).cast<std::string>(), "shape(): profile");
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
          },
          py::arg("profile"), py::kw_only(), py::arg("level") = py::none(), py::arg("energy") = py::none(),
          py::arg("particles") = 64,
          R"(Builds a shape from a curvature profile, the dict a problem file's "shape" holds, e.g.
{'basis': 'fourier', 'cosines': [-1, 0.2], 'sines': [0, 0]}, at a level or energy; returns its
coordinates (N x 2, on the ground) and its validity numbers (valid, problems, self_clearance_m,
strain_margin, stand_offset_m, ...). An invalid shape is returned with its numbers, not raised.)");

    m.def("optimize",
          [](const py::object& problem_arg, const py::kwargs& overrides) {
              // A problem name or file, or the problem as a dict (a problem file's content).
              std::string name;
              nlohmann::json document;
              if (py::isinstance<py::dict>(problem_arg)) {
                  name = "problem (dict)";
                  document = json_from_python(problem_arg, name);
              } else if (py::isinstance<py::str>(problem_arg)) {
                  name = problem_arg.cast<std::string>();
                  document = optim::read_optimize_document(name);
              } else {
                  throw InputError("problem: expected a problem name, a file or a dict");
              }
              if (!document.is_object()) throw InputError(name + ": expected a JSON object");
              if (document.contains("search") && !document["search"].is_object())
                  throw InputError(name + ": search: expected an object");
              std::optional<double> time_limit, target;
              std::string checkpoint, out, trace, constants_file;
              int threads = 0;
              for (const auto& [k, v] : overrides) {
                  const std::string key = py::str(k);
                  const nlohmann::json value = json_from_python(v, "optimize(): " + key);
                  auto number = [&] {
                      if (!value.is_number()) throw InputError("optimize(): " + key + ": expected a number");
                      return value.get<double>();
                  };
                  if (key == "objective") document["objective"] = value;
                  else if (key == "algorithm") document["search"]["global"] = value;
                  else if (key == "local") document["search"]["local"] = value;
                  else if (key == "evals") document["search"]["evaluations"] = value;
                  else if (key == "starts" || key == "seed") document["search"][key] = value;
                  else if (key == "threads") threads = static_cast<int>(number());
                  else if (key == "time_limit") time_limit = number();
                  else if (key == "target") target = number();
                  else if (key == "checkpoint" || key == "out" || key == "trace" || key == "constants") {
                      if (!value.is_string()) throw InputError("optimize(): " + key + ": expected a path");
                      (key == "checkpoint" ? checkpoint : key == "out" ? out : key == "trace" ? trace : constants_file) =
                          value.get<std::string>();
                  } else
                      throw InputError("optimize: unknown option '" + key + "' (objective, algorithm, local, "
                                       "evals, starts, seed, threads, time_limit, target, checkpoint, out, trace, "
                                       "constants)");
              }
              const PhysicalConstants constants =
                  constants_file.empty() ? PhysicalConstants{} : apply_constants(read_constants_file(constants_file));
              optim::OptimizeProblem problem = optim::parse_optimize_problem(document, name, constants, constants_file);
              optim::SearchSettings& settings = problem.search;
              if (threads < 0) throw InputError("optimize(): threads: must be 0 (all cores) or more");
              settings.threads = capped_threads(threads);
              if (time_limit && !(*time_limit > 0)) throw InputError("optimize(): time_limit: must be positive");
              settings.time_limit_s = time_limit;
              settings.target = target;
              settings.checkpoint_path = checkpoint;
              optim::validate(settings);
              prepare_output_file(checkpoint, "checkpoint");
              prepare_output_file(out, "out");
              prepare_output_file(trace, "trace");
              optim::SearchResult r;
              Outcome dish;
              {
                  py::gil_scoped_release release;
                  r = optim::search(problem.objective, settings);
                  if (r.best.valid) dish = simulate(optim::dish_scene(problem.objective), problem.objective.run);
              }
              if (!trace.empty()) optim::write_trace(trace, r);
              if (!r.best.valid)
                  throw InputError(name + ": the search found no valid shape in " + std::to_string(r.evaluations) +
                                   " evaluations: widen the variables' bounds or change the start");
              if (dish.status != RunStatus::ok) throw std::runtime_error("unstable: the dish: " + dish.message);
              const nlohmann::ordered_json file = optim::optimum_shape_file(problem, r, dish);
              if (!out.empty()) write_file_atomically(out, file.dump(2) + "\n");
              py::dict d;
              py::dict parameters;
              for (int i = 0; i < problem.objective.dimension(); ++i)
                  parameters[py::str(problem.objective.variables[i].name)] = r.best_x(i);
              d["best_score"] = r.best.score;
              d["best_parameters"] = parameters;
              d["shape"] = to_python(profile_to_json(problem.objective.spec_at(r.best_x).profile));
              d["outcome"] = to_python(outcome_json(r.best.outcome));
              d["dish"] = to_python(file["optimum"]["dish"]);
              d["height_over_dish"] = file["optimum"]["height_over_dish"].get<double>();
              d["evaluations"] = r.evaluations;
              d["new_evaluations"] = r.new_evaluations;
              d["interrupted"] = r.interrupted;
              d["wall_time_s"] = r.wall_time_s;
              if (file["optimum"].contains("robust")) d["robust"] = to_python(file["optimum"]["robust"]);
              return d;
          },
          py::arg("problem") = "optimize-level3",
          R"(Runs `ringjump optimize` on a problem: an embedded name (default optimize-level3), a problem
file, or the problem itself as a dict (what a problem file holds). Keywords, as the command
line's options: objective, algorithm, local, evals, starts, seed, threads, time_limit [s],
target, checkpoint (a path: saved as it goes, resumed from when it exists), out (the best shape
as a shape file, as --out), trace (every evaluation, CSV), constants (a constants file, as
--constants: the model, and the fit a "robust" problem draws from). Returns best_score, best_parameters,
shape (the profile), outcome, dish (the dish's outcome at the same energy), height_over_dish,
evaluations, new_evaluations, interrupted, wall_time_s.)");

    m.def("sensitivity",
          [](const py::object& study_arg, int threads, const std::optional<std::string>& constants) {
              // An embedded study name, a study file, or the study as a dict.
              optim::Study study;
              if (py::isinstance<py::dict>(study_arg)) {
                  nlohmann::json document = json_from_python(study_arg, "study");
                  if (constants) {
                      if (document.contains("constants"))
                          throw InputError("study: it names its own \"constants\"; drop constants= or the key");
                      document["constants"] = *constants;
                  }
                  study = optim::parse_study(document, "study");
              } else {
                  study = optim::load_study(py::str(study_arg).cast<std::string>(), constants.value_or(""));
              }
              if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
              optim::validate_scene(study);
              std::vector<optim::StudyRow> rows;
              {
                  py::gil_scoped_release release;
                  const ThreadCount scope(threads);
                  rows = optim::run_shard(study, 0, 1, false);
              }
              try {
                  optim::require_some_run(rows, study.name);
              } catch (const UnstableError& e) {
                  throw std::runtime_error(std::string("unstable: ") + e.what());
              }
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
          },
          py::arg("study"), py::arg("threads") = 0, py::arg("constants") = py::none(),
          R"(Runs `ringjump sensitivity` on a study: an embedded name (study-dish-sweep, ...), a study file,
or the study as a dict (what a study file holds). threads: 0 for all cores; the same numbers on
any thread count. constants: a constants file for the nominal point (as --constants; a
parameter may then take its range from the fit's posterior, {'name': 'b_bend', 'sigmas': 2}). Returns the analysis (the keys of the command's JSON) with the runs as numpy
arrays: X (runs x parameters, the design's values) and Y (the apex heights, NaN for a failed run).)");

    m.def("predict",
          [](const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, const std::string& constants, int samples, long seed,
             std::optional<double> quantile, std::optional<double> dt, int threads, bool resample,
             const std::string& units, std::optional<double> smooth) {
              if (!py::isinstance<py::str>(shape)) throw InputError("shape: expected a name or a shape file");
              if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
              if (seed < 0) throw InputError("seed: must not be negative");
              SceneRequest request;
              request.shape = shape.cast<std::string>();
              request.level = level;
              request.energy_J = energy;
              request.particles = particles;
              request.resample = resample;
              request.units = units;
              request.smooth_m = smooth;
              const ConstantsFile file = read_constants_file(constants);
              optim::PredictSettings settings;
              settings.samples = samples;
              settings.seed = static_cast<std::uint64_t>(seed);
              settings.quantile = quantile;
              settings.run.dt_s = dt;
              optim::Prediction p;
              {
                  py::gil_scoped_release release;
                  const ThreadCount scope(threads);
                  try {
                      p = optim::predict(request, file, settings);
                  } catch (const UnstableError& e) {
                      throw std::runtime_error(std::string("unstable: ") + e.what());
                  }
              }
              py::dict d;
              d["nominal_m"] = p.nominal_m;
              d["mean_m"] = p.mean_m;
              d["std_m"] = p.std_m;
              d["q05_m"] = p.q05_m;
              d["q50_m"] = p.q50_m;
              d["q95_m"] = p.q95_m;
              if (p.quantile_m) d["quantile_m"] = *p.quantile_m;
              d["failed"] = p.failed;
              d["first_failure"] = p.first_failure.empty() ? py::object(py::none()) : py::object(py::str(p.first_failure));
              d["apex_m"] = p.apex_m;
              d["has_posterior"] = file.posterior.has_value();
              return d;
          },
          py::arg("shape"), py::kw_only(), py::arg("level") = py::none(), py::arg("energy") = py::none(),
          py::arg("particles") = py::none(), py::arg("constants"), py::arg("samples") = 200,
          py::arg("seed") = 1, py::arg("quantile") = py::none(), py::arg("dt") = py::none(),
          py::arg("threads") = 0, py::arg("resample") = false, py::arg("units") = "m",
          py::arg("smooth") = py::none(),
          R"(Runs `ringjump predict`: the apex of a shape (a preset or a shape file, at a level or energy;
a .csv with resample, units, smooth as simulate())
over `samples` draws of the posterior in the constants file `constants` (calibrate --save), seeded:
the same numbers on any thread count. Returns nominal_m (at the fitted values), mean_m, std_m,
q05_m, q50_m, q95_m, quantile_m (with quantile=Q), failed, first_failure, apex_m (each draw's,
failed ones left out), has_posterior.)");

    m.def("calibrate",
          [](const py::object& data, const std::optional<std::vector<std::string>>& params,
             const std::string& loss, bool cross_validate, double relative_step, int max_iterations,
             int particles, std::optional<double> dt, int threads, const std::map<std::string, double>& priors,
             const std::optional<std::string>& save, const py::object& ring_value) {
              std::vector<optim::Measurement> rows;
              RingDescription ring;  // a JSON data file's, under ring=
              if (data.is_none()) rows = optim::paper_measurements();
              else if (py::isinstance<py::str>(data)) {
                  optim::MeasuredData measured = optim::read_data_file(data.cast<std::string>());
                  rows = std::move(measured.measurements);
                  ring = measured.ring;
              } else rows = optim::parse_measurements(columns_as_csv(data), "data (as a CSV: line 1 the header, line 2 row 0)");
              if (!ring_value.is_none()) ring = ring_over(ring, ring_argument(ring_value));
              optim::CalibrationSettings settings;
              settings.parameters = params ? *params : optim::default_parameters(rows);
              for (const auto& [name, width] : priors) settings.priors[name].width = width;
              settings.loss = loss;
              settings.relative_step = relative_step;
              settings.max_iterations = max_iterations;
              if (particles < 8 || particles > kMaxParticles)
                  throw InputError("particles " + std::to_string(particles) + ": must be from 8 to " +
                                   std::to_string(kMaxParticles));
              if (dt && !(*dt > 0 && *dt <= 1e-3)) throw InputError("dt: must be in (0, 1e-3] s");
              if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
              optim::ModelSetup setup = optim::make_setup(rows, particles, dt);
              if (!ring.empty()) setup.constants = apply_ring(ring, setup.constants, "the ring");
              if (save) prepare_output_file(*save, "save");
              py::dict d;
              optim::Fit fit;
              std::optional<optim::CrossValidation> cv;
              {
                  py::gil_scoped_release release;
                  const ThreadCount scope(threads);
                  fit = optim::calibrate(setup, rows, settings);
                  if (cross_validate) cv = optim::cross_validate(setup, fit, rows, settings);
              }
              py::dict fitted, deviation;
              for (std::size_t i = 0; i < fit.names.size(); ++i) {
                  fitted[py::str(fit.names[i])] = fit.values[i];
                  deviation[py::str(fit.names[i])] = fit.values[i] * fit.log_std_dev[i];
              }
              d["fitted"] = fitted;
              d["std_dev"] = deviation;
              d["simulated_m"] = fit.simulated_m;
              d["rms_relative_error"] = fit.rms_relative_error;
              d["max_relative_error"] = fit.max_relative_error;
              d["cv_rms_relative_error"] = cv ? py::cast(cv->rms_relative_error) : py::none();
              d["cv_max_relative_error"] = cv ? py::cast(cv->max_relative_error) : py::none();
              py::dict at_bound;
              for (std::size_t i = 0; i < fit.names.size(); ++i)
                  at_bound[py::str(fit.names[i])] = fit.at_bound[i].empty() ? py::none() : py::cast(fit.at_bound[i]);
              d["at_bound"] = at_bound;
              d["chi2"] = fit.chi2;
              d["chi2_prior"] = fit.chi2_prior;
              d["dof"] = fit.dof;
              d["chi2_per_dof"] = fit.dof > 0 ? py::cast(fit.chi2_per_dof) : py::none();
              d["termination_type"] = fit.termination_type;
              d["summary"] = fit.summary;
              if (save) {
                  const std::string name = data.is_none() ? "the paper's 12 measured heights (Table I)"
                                           : py::isinstance<py::str>(data) ? data.cast<std::string>()
                                                                           : "columns from Python";
                  const std::string text =
                      constants_file_json(optim::fit_constants_file(setup, fit, rows, name)).dump(2) + "\n";
                  (void)parse_constants_file(nlohmann::json::parse(text), *save);
                  write_file_atomically(*save, text);
              }
              return d;
          },
          py::arg("data") = py::none(), py::arg("params") = py::none(), py::arg("loss") = "none",
          py::arg("cross_validate") = false, py::arg("relative_step") = 0.05,
          py::arg("max_iterations") = 40, py::arg("particles") = 64,
          py::arg("dt") = py::none(), py::arg("threads") = 0,
          py::arg("priors") = std::map<std::string, double>{}, py::arg("save") = py::none(),
          py::arg("ring") = py::none(),
          R"(Runs `ringjump calibrate`: fits params (default b_bend and the widths of the presets the data name; b_ground
only by name, best with a prior) to
measured heights. data: None (the paper's Table I), a CSV file, or columns: a dict of equal-length
sequences (or a pandas DataFrame, or anything with .items() of columns) named as the CSV's
header: shape, level or stored_energy_J, height_mm or height_m, and optionally sigma_mm or
sigma_m (None or NaN for an empty cell). Keywords as the command line's options: loss,
relative_step, max_iterations, particles, dt, threads, cross_validate; priors: {name: width} as
--prior, a Gaussian prior on ln name about its start value with that standard deviation. Returns
fitted, std_dev, simulated_m, rms_relative_error, max_relative_error, cv_* (with
cross_validate=True), at_bound ({name: 'lower', 'upper' or None}), chi2, chi2_prior, dof,
chi2_per_dof (None when dof <= 0), termination_type (Ceres': CONVERGENCE, NO_CONVERGENCE, ...),
summary. save: a path, as --save: the fit as a constants file for constants= elsewhere. A JSON
data file ({"ring": {...}, "measurements": [{...}, ...]}) carries the ring it was measured on;
ring= (a preset, a ring file or a dict, as simulate()'s) is over it.)");
}
