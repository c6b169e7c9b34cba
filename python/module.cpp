// The Python module `ringjump`: simulate scenes (one, or many in parallel without the GIL),
// build shapes, optimise and calibrate, with the command line's problem files and messages.

#include <omp.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/calibration.hpp>
#include <ringjump/errors.hpp>
#include <ringjump/json_reader.hpp>
#include <ringjump/limits.hpp>
#include <ringjump/model.hpp>
#include <ringjump/objective.hpp>
#include <ringjump/optimize_problem.hpp>
#include <ringjump/problem.hpp>
#include <ringjump/search.hpp>
#include <ringjump/shapes.hpp>
#include <ringjump/simulate.hpp>
#include <ringjump/version.hpp>

namespace py = pybind11;
using namespace ringjump;

namespace {

// nlohmann JSON (ordered or not) to Python objects, through the json module: exact for numbers
// and strings.
template <class Json>
py::object to_python(const Json& j) {
    return py::module_::import("json").attr("loads")(j.dump());
}

py::array_t<double> points_array(const Points& x) {
    py::array_t<double> a({static_cast<py::ssize_t>(x.cols()), static_cast<py::ssize_t>(2)});
    auto m = a.mutable_unchecked<2>();
    for (Eigen::Index k = 0; k < x.cols(); ++k) m(k, 0) = x(0, k), m(k, 1) = x(1, k);
    return a;
}

// The paper's constants with keyword overrides, named as on the command line.
PhysicalConstants constants_from(const py::dict& kw) {
    PhysicalConstants c;
    for (const auto& [key, value] : kw) {
        const std::string name = py::str(key);
        double number = 0;
        try {
            number = value.cast<double>();
        } catch (const py::cast_error&) {
            throw InputError(name + ": " + std::string(py::str(py::repr(value))) + " is not a number");
        }
        set_constant(c, name, number);
    }
    return c;
}

struct Job {
    Scene scene;
    RunOptions run;
    bool record = false;
    Outcome outcome;
    Recording recording;
};

// A scene from Python arguments: a name or file with a level or energy, or an (N, 2) array.
Job make_job(const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, std::optional<double> dt, bool full, bool record,
             const py::dict& constants) {
    Job job;
    const PhysicalConstants c = constants_from(constants);
    if (py::isinstance<py::str>(shape)) {
        SceneRequest request;
        request.shape = shape.cast<std::string>();
        request.level = level;
        request.energy_J = energy;
        request.particles = particles;
        job.scene = make_scene(request, c);
    } else {
        const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(shape);
        if (!a || a.ndim() != 2 || a.shape(1) != 2)
            throw InputError("shape: expected a name, a file, or an (N, 2) array of coordinates");
        if (level || energy) throw InputError("an array of coordinates fixes its own stored energy; drop the energy/level");
        if (a.shape(0) < 8) throw InputError("a ring needs at least 8 particles");
        if (a.shape(0) > kMaxParticles)
            throw InputError("the array has " + std::to_string(a.shape(0)) +
                             " particles, above the limit of " + std::to_string(kMaxParticles));
        Points raw(2, a.shape(0));
        for (py::ssize_t k = 0; k < a.shape(0); ++k) raw(0, k) = a.at(k, 0), raw(1, k) = a.at(k, 1);
        for (py::ssize_t k = 0; k < a.shape(0); ++k)
            if (!std::isfinite(raw(0, k)) || !std::isfinite(raw(1, k)))
                throw InputError("the array: particle " + std::to_string(k) +
                                 " has a coordinate that is not a finite number");
        const Model model = make_model(c, static_cast<int>(raw.cols()));
        job.scene = {model, prepare_traced_shape(model, raw, "the array")};
    }
    job.run.dt_s = dt;
    job.run.full = full || record;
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
             const py::kwargs& constants) {
              Job job = make_job(shape, level, energy, particles, dt, full, record, constants);
              {
                  py::gil_scoped_release release;
                  run(job);
              }
              return result(job);
          },
          py::arg("shape"), py::kw_only(), py::arg("level") = py::none(), py::arg("energy") = py::none(),
          py::arg("particles") = py::none(), py::arg("dt") = py::none(), py::arg("full") = false,
          py::arg("record") = false,
          R"(Simulates one jump and returns its outcome as a dict (the keys of `ringjump simulate --json`,
with apex_height_m, takeoff_time_s, conversion, ...). Needs numpy only for arrays in or out.

shape: 'oval', a preset ('cap', 'cup', 'peanut', 'dish'), a shape file (.json or .csv), or an
    (N, 2) numpy array of particle coordinates in metres, counterclockwise.
level / energy: the paper's level 1, 2, 3 or a stored energy in J (not for coordinates).
particles: N for shapes built from a profile; dt: time step [s] (default: 1.5e-5 s, less for a
    nearly undamped ring, as the command line); full: no shortcuts.
record: also return 'series' (numpy arrays against time), 'frames_m' (frames x N x 2) and
    'initial_coordinates_m'; implies full.
Further keywords override constants: k_bend, b_bend (at N = 64), k_ground, b_ground, mu_static, mu_kinetic.
Raises InputError (a ValueError) with the command line's message for bad input, RuntimeError if unstable.)");

    m.def("simulate_many",
          [](const py::list& scenes, int threads) {
              std::vector<Job> jobs;
              std::size_t index = 0;
              for (const py::handle& h : scenes) {
                  const std::size_t i = index++;
                  if (!py::isinstance<py::dict>(h))
                      throw InputError("scenes[" + std::to_string(i) + "]: expected a dict of simulate()'s arguments");
                  const py::dict d = h.cast<py::dict>();
                  py::dict constants;
                  std::optional<int> level, particles;
                  std::optional<double> energy;
                  std::optional<double> dt;
                  bool full = false;
                  py::object shape = py::str("oval");
                  for (const auto& [k, v] : d) {
                      const std::string key = py::str(k);
                      if (key == "shape") shape = py::reinterpret_borrow<py::object>(v);
                      else if (key == "level") level = scene_value<int>(v, i, key);
                      else if (key == "energy") energy = scene_value<double>(v, i, key);
                      else if (key == "particles") particles = scene_value<int>(v, i, key);
                      else if (key == "dt") dt = scene_value<double>(v, i, key);
                      else if (key == "full") full = scene_value<bool>(v, i, key);
                      else constants[k] = v;
                  }
                  try {
                      jobs.push_back(make_job(shape, level, energy, particles, dt, full, false, constants));
                  } catch (const InputError& e) {
                      throw InputError("scenes[" + std::to_string(i) + "]: " + e.what());
                  } catch (const py::cast_error&) {
                      throw InputError("scenes[" + std::to_string(i) + "]: a constant is not a number");
                  }
              }
              if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
              // No exception may leave the parallel loop (it would end the interpreter): each
              // scene's is kept and the first raised after the loop, naming its scene.
              std::vector<std::exception_ptr> errors(jobs.size());
              {
                  py::gil_scoped_release release;
                  const int count = static_cast<int>(jobs.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? capped_threads(threads) : omp_get_max_threads())
                  for (int i = 0; i < count; ++i) {
                      try {
                          run(jobs[i]);
                      } catch (...) {
                          errors[i] = std::current_exception();
                      }
                  }
              }
              for (std::size_t i = 0; i < errors.size(); ++i) {
                  if (!errors[i]) continue;
                  try {
                      std::rethrow_exception(errors[i]);
                  } catch (const InputError& e) {
                      throw InputError("scenes[" + std::to_string(i) + "]: " + e.what());
                  }
              }
              py::list out;
              for (const Job& job : jobs) out.append(result(job));
              return out;
          },
          py::arg("scenes"), py::arg("threads") = 0,
          R"(Simulates a list of scenes in parallel (OpenMP, the GIL released) and returns their outcomes
in order. Each scene is a dict of simulate()'s arguments, e.g. {'shape': 'dish', 'level': 3}.
threads: 0 for all cores. The same numbers on any thread count.)");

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
          [](const std::string& problem_name, const py::kwargs& overrides) {
              nlohmann::json document = optim::read_optimize_document(problem_name);
              for (const auto& [k, v] : overrides) {
                  const std::string key = py::str(k);
                  const nlohmann::json value = parse_json_strict(
                      py::module_::import("json").attr("dumps")(v).cast<std::string>(), "optimize(): " + key);
                  if (key == "objective") document["objective"] = value;
                  else if (document.contains("search") && !document["search"].is_object())
                      throw InputError(problem_name + ": search: expected an object");
                  else if (key == "algorithm") document["search"]["global"] = value;
                  else if (key == "local") document["search"]["local"] = value;
                  else if (key == "evals") document["search"]["evaluations"] = value;
                  else if (key == "starts" || key == "seed" || key == "threads") document["search"][key] = value;
                  else throw InputError("optimize: unknown option '" + key + "' (objective, algorithm, local, evals, starts, seed, threads)");
              }
              optim::OptimizeProblem problem = optim::parse_optimize_problem(document, problem_name, PhysicalConstants{});
              optim::SearchResult r;
              {
                  py::gil_scoped_release release;
                  r = optim::search(problem.objective, problem.search);
              }
              py::dict d;
              py::dict parameters;
              for (int i = 0; i < problem.objective.dimension(); ++i)
                  parameters[py::str(problem.objective.variables[i].name)] = r.best_x(i);
              d["best_score"] = r.best.score;
              d["best_parameters"] = parameters;
              d["shape"] = to_python(profile_to_json(problem.objective.spec_at(r.best_x).profile));
              d["outcome"] = to_python(outcome_json(r.best.outcome));
              d["evaluations"] = r.evaluations;
              d["wall_time_s"] = r.wall_time_s;
              return d;
          },
          py::arg("problem") = "optimize-level3",
          R"(Runs `ringjump optimize` on a problem file or embedded problem (default optimize-level3);
keyword overrides: objective, algorithm, local, evals, starts, seed, threads. Returns best_score,
best_parameters, shape (the profile), outcome, evaluations, wall_time_s.)");

    m.def("calibrate",
          [](const std::optional<std::string>& data, const std::optional<std::vector<std::string>>& params,
             const std::string& loss, bool cross_validate) {
              const std::vector<optim::Measurement> rows = data ? optim::read_measurements(*data) : optim::paper_measurements();
              optim::CalibrationSettings settings;
              if (params) settings.parameters = *params;
              settings.loss = loss;
              const optim::ModelSetup setup = optim::make_setup(rows, 64, kDefaultTimeStep_s);
              py::dict d;
              optim::Fit fit;
              std::optional<optim::CrossValidation> cv;
              {
                  py::gil_scoped_release release;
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
              d["summary"] = fit.summary;
              return d;
          },
          py::arg("data") = py::none(), py::arg("params") = py::none(), py::arg("loss") = "none",
          py::arg("cross_validate") = false,
          R"(Runs `ringjump calibrate`: fits params (default b_bend, b_ground and the presets' widths) to
the measurements in a CSV data file (default: the paper's Table I). Returns fitted, std_dev,
simulated_m, rms_relative_error, max_relative_error, cv_* (with cross_validate=True), summary.)");
}
