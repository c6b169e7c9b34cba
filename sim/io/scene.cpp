#include <ringjump/sim/io/scene.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace ringjump {

namespace {

// The energy a request asks for (its energy, its level, else level 3), checked against the
// limits a user's request has: InputError otherwise.
double requested_energy(const SceneRequest& request) {
    if (request.energy_J && request.level) throw InputError("give an energy or a level, not both");
    // A request's energy (the command line's --energy, Python's energy=): below the floor the
    // rise is rounding and the conversion a ratio of noise (limits.hpp). The library's own
    // shape builders take any energy (small vibrations are tested with them).
    if (request.energy_J && std::isfinite(*request.energy_J) && *request.energy_J > 0 &&
        *request.energy_J < kMinStoredEnergy_J) {
        std::ostringstream out;
        out << "energy " << *request.energy_J << " J is below the least a shape may store, "
            << kMinStoredEnergy_J << " J (0 gives the circle, for the oval)";
        throw InputError(out.str());
    }
    if (request.energy_J && *request.energy_J > 100)
        throw InputError("energy " + std::to_string(*request.energy_J) + " J: above the limit of 100 J");
    return request.energy_J ? *request.energy_J : level_energy(request.level.value_or(3));
}

// The options of a file of coordinates, refused for any other shape (they would do nothing).
void require_no_outline_options(const SceneRequest& request) {
    if (request.resample || request.smooth_m || request.units != "m")
        throw InputError("shape '" + request.shape + "': resample, units and smooth apply to a file "
                         "of coordinates (.csv) only");
}

}  // namespace

void apply_fitted_width(ShapeSpec& spec, double width, const std::string& shape) {
    CurvatureProfile& p = spec.profile;
    if (p.basis != CurvatureProfile::Basis::bumps || p.bumps.empty())
        throw InputError("'" + shape + "': a dent width is given for it, but it has no dents (bumps)");
    for (CurvatureProfile::Bump& b : p.bumps) b.width = width;
    spec.yield_strain = std::numeric_limits<double>::infinity();
}

Scene make_scene(const ShapeProblem& problem, const SceneRequest& request,
                 const PhysicalConstants& constants) {
    const double energy = requested_energy(request);
    require_no_outline_options(request);
    const Model model = make_model(constants, request.particles.value_or(problem.particles));
    ShapeSpec spec = problem.spec;
    if (const auto width = request.shape_widths.find(request.shape); width != request.shape_widths.end())
        apply_fitted_width(spec, width->second, request.shape);
    spec.stored_energy_J =
        request.energy_J || request.level ? energy : problem.stored_energy_J.value_or(energy);
    std::ostringstream what;
    what << "'" << request.shape << "' at " << spec.stored_energy_J << " J";
    ShapeResult built = build_shape(model, spec);
    if (!built.validity.valid())
        throw InputError(what.str() + " cannot be built: " + built.validity.problems());
    Scene scene{model, std::move(built.position), {}};
    scene.hold = built.hold;
    return scene;
}

Scene make_scene(const SceneRequest& request, const PhysicalConstants& constants) {
    const double energy = requested_energy(request);  // checked before any work, whatever the shape
    const std::string& shape = request.shape;
    if (shape == "oval") {
        require_no_outline_options(request);
        const Model model = make_model(constants, request.particles.value_or(64));
        return {model, oval_shape(model, energy)};
    }
    std::error_code error;
    if (std::filesystem::is_directory(shape, error))
        throw InputError("shape '" + shape + "' is a folder; give a shape name or file");
    const bool is_file = std::filesystem::exists(shape, error);
    if (is_preset(shape) || (is_file && shape.size() > 5 && shape.substr(shape.size() - 5) == ".json")) {
        return make_scene(is_file ? load_shape_problem(shape) : preset_problem(shape), request, constants);
    }
    if (!is_file) {
        const bool looks_like_path =
            shape.find('/') != std::string::npos || shape.find('.') != std::string::npos;
        throw InputError(looks_like_path ? "shape file '" + shape + "' does not exist"
                                         : "unknown shape '" + shape +
                                               "': give oval, cap, cup, peanut, dish, a problem "
                                               "file (.json) or particle coordinates (.csv)");
    }
    if (request.energy_J || request.level)
        throw InputError("a file of coordinates fixes its own stored energy; drop the energy/level");
    // Bad units or particles are refused before the file is read.
    (void)metres_per_unit(request.units, "units");
    if (request.resample) {
        (void)make_model(constants, request.particles.value_or(64));
        return make_scene(read_outline_points(shape), request, constants);
    }
    if (request.smooth_m)
        throw InputError("'" + shape + "': smoothing applies to a resampled outline (add --resample)");
    const Points raw = read_shape_csv(shape);
    if (request.particles && *request.particles != raw.cols())
        throw InputError("particles " + std::to_string(*request.particles) + " but '" + shape +
                         "' has " + std::to_string(raw.cols()) +
                         " (an outline resampled to any count: --resample)");
    return make_scene(raw, request, constants);
}

Scene make_scene(const Points& raw, const SceneRequest& request, const PhysicalConstants& constants) {
    const double metres = metres_per_unit(request.units, "units");
    if (request.resample) {
        const Model model = make_model(constants, request.particles.value_or(64));
        TracedRing ring = ring_from_outline(model, clean_outline(raw, metres, request.shape),
                                            request.smooth_m, request.shape);
        Scene scene{model, std::move(ring.position), {}};
        scene.resample = ring.report;
        return scene;
    }
    const Model model = make_model(constants, static_cast<int>(raw.cols()));
    return {model, prepare_traced_shape(model, raw * metres, request.shape)};
}

}  // namespace ringjump
