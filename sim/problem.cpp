#include "problem.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "errors.hpp"
#include "json_reader.hpp"

namespace ringjump {

namespace detail {
const std::map<std::string, const char*>& embedded_problems();
}

namespace {

using Json = nlohmann::json;

using Reader = JsonReader;

CurvatureProfile parse_profile(const Json& shape, const Reader& read) {
    CurvatureProfile profile;
    const Json& basis = read.member(shape, "shape", "basis");
    if (!basis.is_string()) read.fail("shape.basis", "expected a string");
    const std::string name = basis.get<std::string>();
    if (name == "fourier") {
        profile.basis = CurvatureProfile::Basis::fourier;
        profile.cosines = read.numbers(read.member(shape, "shape", "cosines"), "shape.cosines");
        profile.sines = read.numbers(read.member(shape, "shape", "sines"), "shape.sines");
    } else if (name == "nodes") {
        profile.basis = CurvatureProfile::Basis::nodes;
        profile.nodes = read.numbers(read.member(shape, "shape", "nodes"), "shape.nodes");
    } else if (name == "bumps") {
        profile.basis = CurvatureProfile::Basis::bumps;
        const Json& bumps = read.member(shape, "shape", "bumps");
        if (!bumps.is_array()) read.fail("shape.bumps", "expected an array");
        for (std::size_t i = 0; i < bumps.size(); ++i) {
            const std::string path = "shape.bumps[" + std::to_string(i) + "]";
            CurvatureProfile::Bump b;
            b.at = read.number(read.member(bumps[i], path, "at"), path + ".at");
            b.width = read.number(read.member(bumps[i], path, "width"), path + ".width");
            b.height = read.number(read.member(bumps[i], path, "height"), path + ".height");
            profile.bumps.push_back(b);
        }
    } else {
        read.fail("shape.basis", "unknown basis '" + name + "' (fourier, nodes or bumps)");
    }
    if (shape.contains("flat_runs")) {
        const Json& runs = shape.at("flat_runs");
        if (!runs.is_array()) read.fail("shape.flat_runs", "expected an array");
        for (std::size_t i = 0; i < runs.size(); ++i) {
            const std::string path = "shape.flat_runs[" + std::to_string(i) + "]";
            CurvatureProfile::FlatRun run;
            run.at = read.number(read.member(runs[i], path, "at"), path + ".at");
            const double count = read.number(read.member(runs[i], path, "particles"), path + ".particles");
            if (!is_whole_int(count)) read.fail(path + ".particles", "expected a whole number");
            run.particles = static_cast<int>(count);
            profile.flat_runs.push_back(run);
        }
    }
    if (const std::string problem = profile.validate(); !problem.empty()) read.fail("shape", problem);
    return profile;
}

}  // namespace

ShapeProblem parse_shape_problem(const Json& document, const std::string& where) {
    const Reader read{where};
    ShapeProblem problem;
    problem.name = where;
    if (document.contains("description") && document.at("description").is_string())
        problem.description = document.at("description").get<std::string>();
    problem.spec.profile = parse_profile(read.member(document, "(top)", "shape"), read);
    const double particles = read.number(document, "(top)", "particles", 64);
    if (!is_whole_int(particles) || particles < 8)
        read.fail("particles", "expected a whole number of at least 8");
    problem.particles = static_cast<int>(particles);
    for (CurvatureProfile::FlatRun& run : problem.spec.profile.flat_runs) run.of_particles = problem.particles;
    if (document.contains("validity")) {
        const Json& v = document.at("validity");
        problem.spec.self_gap_m = read.number(v, "validity", "self_gap_m", problem.spec.self_gap_m);
        problem.spec.yield_strain = read.number(v, "validity", "yield_strain", problem.spec.yield_strain);
        problem.spec.thickness_m = read.number(v, "validity", "thickness_m", problem.spec.thickness_m);
        if (v.contains("rotate_to_rest")) {
            if (!v.at("rotate_to_rest").is_boolean()) read.fail("validity.rotate_to_rest", "expected true or false");
            problem.spec.rotate_to_rest = v.at("rotate_to_rest").get<bool>();
        }
        if (!(problem.spec.self_gap_m >= 0)) read.fail("validity.self_gap_m", "must be non-negative");
        if (!(problem.spec.yield_strain > 0)) read.fail("validity.yield_strain", "must be positive");
        if (!(problem.spec.thickness_m > 0)) read.fail("validity.thickness_m", "must be positive");
    }
    if (document.contains("stored_energy_J")) {
        problem.stored_energy_J = read.number(document.at("stored_energy_J"), "stored_energy_J");
        if (!(*problem.stored_energy_J > 0)) read.fail("stored_energy_J", "must be positive");
    }
    if (document.contains("preset")) problem.preset = document.at("preset");
    return problem;
}

ShapeProblem load_shape_problem(const std::string& path) {
    return parse_shape_problem(read_json_file(path), path);
}

Json profile_to_json(const CurvatureProfile& profile) {
    Json shape;
    shape["basis"] = basis_name(profile.basis);
    switch (profile.basis) {
        case CurvatureProfile::Basis::fourier:
            shape["cosines"] = profile.cosines;
            shape["sines"] = profile.sines;
            break;
        case CurvatureProfile::Basis::nodes: shape["nodes"] = profile.nodes; break;
        case CurvatureProfile::Basis::bumps:
            shape["bumps"] = Json::array();
            for (const auto& b : profile.bumps)
                shape["bumps"].push_back({{"at", b.at}, {"width", b.width}, {"height", b.height}});
            break;
    }
    if (!profile.flat_runs.empty()) {
        shape["flat_runs"] = Json::array();
        for (const auto& r : profile.flat_runs)
            shape["flat_runs"].push_back({{"at", r.at}, {"particles", r.particles}});
    }
    return shape;
}

const char* embedded_problem_text(const std::string& name) {
    const auto& problems = detail::embedded_problems();
    const auto it = problems.find(name);
    return it == problems.end() ? nullptr : it->second;
}

const std::vector<std::string>& paper_shapes() {
    static const std::vector<std::string> shapes = {"cap", "cup", "peanut", "dish"};
    return shapes;
}

bool is_preset(const std::string& name) {
    for (const std::string& s : paper_shapes())
        if (s == name) return true;
    return false;
}

ShapeProblem preset_problem(const std::string& name) {
    const char* text = is_preset(name) ? embedded_problem_text(name) : nullptr;
    if (!text) throw InputError("no preset '" + name + "' (presets: cap, cup, peanut, dish)");
    ShapeProblem problem = parse_shape_problem(Json::parse(text), "problems/" + name + ".json");
    problem.name = name;
    return problem;
}

std::vector<PaperRow> paper_table() {
    const Json paper = Json::parse(embedded_problem_text("paper"));
    std::vector<PaperRow> rows;
    for (const Json& r : paper.at("table1")) {
        PaperRow row;
        row.shape = r.at("shape").get<std::string>();
        row.level = r.at("level").get<int>();
        row.stored_energy_J = level_energy(row.level);
        row.experiment_m = r.at("experiment_mm").get<double>() * 1e-3;
        row.paper_simulation_m = r.at("paper_simulation_mm").get<double>() * 1e-3;
        for (const Json& c : paper.at("table2"))
            if (c.at("shape") == row.shape && c.at("level") == row.level)
                row.paper_conversion = c.at("conversion_percent").get<double>() * 1e-2;
        rows.push_back(row);
    }
    return rows;
}

double level_energy(int level) {
    if (level < 1 || level > 3)
        throw InputError("level " + std::to_string(level) + ": the paper's levels are 1, 2, 3");
    static const double stored[3] = {4.40e-2, 7.93e-2, 11.63e-2};
    return stored[level - 1];
}

}  // namespace ringjump

namespace ringjump {

Scene make_scene(const SceneRequest& request, const PhysicalConstants& constants) {
    if (request.energy_J && request.level) throw InputError("give an energy or a level, not both");
    auto energy = [&] {
        if (request.energy_J) return *request.energy_J;
        return level_energy(request.level.value_or(3));
    };
    const std::string& shape = request.shape;
    if (shape == "oval") {
        const Model model = make_model(constants, request.particles.value_or(64));
        return {model, oval_shape(model, energy())};
    }
    const bool is_file = std::filesystem::exists(shape);
    if (is_preset(shape) || (is_file && shape.size() > 5 && shape.substr(shape.size() - 5) == ".json")) {
        const ShapeProblem problem = is_file ? load_shape_problem(shape) : preset_problem(shape);
        const Model model = make_model(constants, request.particles.value_or(problem.particles));
        ShapeSpec spec = problem.spec;
        spec.stored_energy_J =
            request.energy_J || request.level ? energy() : problem.stored_energy_J.value_or(energy());
        std::ostringstream what;
        what << "'" << shape << "' at " << spec.stored_energy_J << " J";
        return {model, make_shape(model, spec, what.str())};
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
    const Points raw = read_shape_csv(shape);
    if (request.particles && *request.particles != raw.cols())
        throw InputError("particles " + std::to_string(*request.particles) + " but '" + shape +
                         "' has " + std::to_string(raw.cols()));
    const Model model = make_model(constants, static_cast<int>(raw.cols()));
    return {model, prepare_traced_shape(model, raw, shape)};
}

}  // namespace ringjump
