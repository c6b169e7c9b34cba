// One simulate() call's scene, run and outcome as a dict (job.hpp).
#include "job.hpp"

#include <pybind11/numpy.h>

#include <cmath>

#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/shapes/outline.hpp>

#include "convert.hpp"

namespace ringjump::python {

namespace {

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

// What record=True adds: the series against time, the frames and the initial coordinates.
void add_recording(py::dict& d, const Job& job) {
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

}  // namespace

SceneRequest scene_request(std::optional<int> level, std::optional<double> energy,
                           std::optional<int> particles, const OutlineKeywords& outline) {
    SceneRequest request;
    request.level = level;
    request.energy_J = energy;
    request.particles = particles;
    request.resample = outline.resample;
    request.units = outline.units;
    request.smooth_m = outline.smooth_m;
    return request;
}

Job make_job(const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, std::optional<double> dt, bool full, bool record,
             bool self_contact, const OutlineKeywords& outline, const py::dict& constants) {
    Job job;
    SceneRequest request = scene_request(level, energy, particles, outline);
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

py::dict result(const Job& job) {
    if (job.outcome.status != RunStatus::ok)
        throw std::runtime_error("unstable: " + job.outcome.message);
    py::dict d = to_python(outcome_json(job.outcome));
    if (job.scene.resample) d["resample"] = to_python(resample_json(*job.scene.resample));
    if (job.record) add_recording(d, job);
    return d;
}

}  // namespace ringjump::python
