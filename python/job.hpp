// One simulate() call's scene from Python arguments, its run, and its outcome as a dict: shared
// by simulate() and simulate_many(), the scene keywords by predict() too.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <string>

#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump::python {

namespace py = pybind11;

struct Job {
    Scene scene;
    RunOptions run;
    bool record = false;
    Outcome outcome;
    Recording recording;
};

// How coordinates (a .csv file or an array) are taken: simulate()'s resample, units, smooth.
struct OutlineKeywords {
    bool resample = false;
    std::string units = "m";
    std::optional<double> smooth_m;
};

// The scene keywords of simulate() and predict() as a request (its shape still to be named).
SceneRequest scene_request(std::optional<int> level, std::optional<double> energy,
                           std::optional<int> particles, const OutlineKeywords& outline);

// A Job ready to run from simulate()'s arguments: the scene of a name or file at a level or
// energy, of a profile or shape problem dict, or of an (N, 2) array, built by make_scene on the
// constants the other keywords choose (constants_from). InputError for bad input.
Job make_job(const py::object& shape, std::optional<int> level, std::optional<double> energy,
             std::optional<int> particles, std::optional<double> dt, bool full, bool record,
             bool self_contact, const OutlineKeywords& outline, const py::dict& constants);

// Runs the job (no Python inside: the GIL may be released).
void run(Job& job);

// The outcome as simulate() returns it; RuntimeError("unstable: ...") if the run was not ok.
py::dict result(const Job& job);

}  // namespace ringjump::python
