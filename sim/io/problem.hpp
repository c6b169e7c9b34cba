// Problem files (JSON, problems/): shape problems, the paper's tables, and the copies of
// problems/*.json embedded in the program so that presets work from any folder.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/io/embedded_problems.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump {

// A shape problem: a curvature profile with its validity settings; the stored energy is set by
// whoever builds it (a level, an --energy, an optimiser's constraint).
struct ShapeProblem {
    std::string name;         // preset name or file path
    std::string description;
    int particles = 64;
    ShapeSpec spec;
    // The energy the shape was made for (an optimiser's result); used when a request names no
    // energy or level.
    std::optional<double> stored_energy_J;
    nlohmann::json preset;    // for presets: the parameter, its rule and what it achieved
    // The ring the shape is for (its "ring" section; empty: whatever ring the run is on). A
    // command applies it under the ring of its own flags (choose_constants).
    RingDescription ring;
};

// Reads {"shape": {...}, "particles": N, "validity": {...}, "stored_energy_J": E (optional),
// "ring": {...} (optional)};
// `where` names the source in errors.
ShapeProblem parse_shape_problem(const nlohmann::json& document, const std::string& where);
ShapeProblem load_shape_problem(const std::string& path);
// The ring a shape request names: a shape file's (.json) "ring" section, else none (a preset, the
// oval, coordinates). InputError for a file that cannot be read.
RingDescription ring_of_shape(const std::string& shape);
// The shape keys of a larger document (an optimisation problem): description, shape, particles,
// validity, stored_energy_J, preset, ring, strictly; other top-level keys are the caller's to check.
ShapeProblem parse_shape_part(const nlohmann::json& document, const std::string& where);
nlohmann::json profile_to_json(const CurvatureProfile& profile);

// The preset `name` (cap, cup, peanut, dish); InputError listing the presets otherwise.
ShapeProblem preset_problem(const std::string& name);
bool is_preset(const std::string& name);
const std::vector<std::string>& paper_shapes();  // cap, cup, peanut, dish

// One row of the paper's Tables I and II.
struct PaperRow {
    std::string shape;
    int level = 0;
    double stored_energy_J = 0;
    double experiment_m = 0;
    double paper_simulation_m = 0;
    double paper_conversion = 0;  // Table II, as a fraction
};
std::vector<PaperRow> paper_table();
// Stored energy above the circle of the paper's level 1, 2 or 3 (InputError otherwise).
double level_energy(int level);

}  // namespace ringjump
