// Scenes from what a user names: a preset, a shape file, coordinates or the oval, at an energy
// or the paper's level, on given constants.
#pragma once

#include <map>
#include <optional>
#include <string>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump {

// What a user names as a shape: `oval`, a preset (cap, cup, peanut, dish), a shape problem
// file (.json) or a file of particle coordinates (.csv); with a stored energy (or the paper's
// level) for the shapes built from a profile.
struct SceneRequest {
    std::string shape = "oval";
    std::optional<double> energy_J;
    std::optional<int> level;      // 1, 2, 3; else the problem file's stored_energy_J, else 3
    std::optional<int> particles;  // overrides the problem's (64 by default)
    // Dent widths by shape name (a constants file's fitted widths): applied when `shape` is
    // that name, as the calibration fitted them (the yield rule lifted, as in the fit).
    std::map<std::string, double> shape_widths;
    // A file of coordinates (.csv) only: taken as an outline of any spacing, direction and
    // point count, resampled to `particles` (default 64) at equal arc length (outline.hpp);
    // else the strict file of particles. `units` of its coordinates, m or mm; `smooth_m`, a
    // Gaussian width over arc length for a noisy trace (with `resample` only).
    bool resample = false;
    std::string units = "m";
    std::optional<double> smooth_m;
};

// A fitted dent width (a constants file's) applied to a shape: every dent at that width, and the
// yield rule lifted as the calibration lifted it (calibration.cpp, make_setup: a measured ring
// existed), so the fit's heights are what the shape gives. InputError when it has no dents.
void apply_fitted_width(ShapeSpec& spec, double width, const std::string& shape);

// Builds the scene, or throws InputError saying what is wrong with the request or the shape. A
// resampled outline's report (resample_json) is the scene's `resample`.
Scene make_scene(const SceneRequest& request, const PhysicalConstants& constants);
// The scene of a shape problem already read (a file's, a preset's, a Python dict's), at the
// request's energy or level, else the problem's own energy, else level 3; request.shape names it
// in messages.
Scene make_scene(const ShapeProblem& problem, const SceneRequest& request,
                 const PhysicalConstants& constants);
// The scene of coordinates already read (a file's, Python's (N, 2) array), in request.units and
// named request.shape in messages: with request.resample an outline resampled to
// request.particles (default 64), else the ring's particles themselves. What coordinates cannot
// take (an energy, smooth_m without resample, too few points) the caller refuses, in its words.
Scene make_scene(const Points& raw, const SceneRequest& request, const PhysicalConstants& constants);

}  // namespace ringjump
