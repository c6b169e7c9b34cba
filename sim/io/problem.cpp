#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/embedded_problems.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <fstream>
#include <map>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

namespace {

using Json = nlohmann::json;

using Reader = JsonReader;

CurvatureProfile parse_profile(const Json& shape, const Reader& read) {
    CurvatureProfile profile;
    read.object(shape, "shape");
    const std::string name = read.text(read.member(shape, "shape", "basis"), "shape.basis");
    if (name == "fourier") {
        read.only_keys(shape, "shape", {"basis", "cosines", "sines", "flat_runs"});
        profile.basis = CurvatureProfile::Basis::fourier;
        profile.cosines = read.numbers(read.member(shape, "shape", "cosines"), "shape.cosines");
        profile.sines = read.numbers(read.member(shape, "shape", "sines"), "shape.sines");
        if (profile.cosines.size() > 1000) read.fail("shape.cosines", "more than 1000 modes");
    } else if (name == "nodes") {
        read.only_keys(shape, "shape", {"basis", "nodes", "flat_runs"});
        profile.basis = CurvatureProfile::Basis::nodes;
        profile.nodes = read.numbers(read.member(shape, "shape", "nodes"), "shape.nodes");
        if (profile.nodes.size() > 1000) read.fail("shape.nodes", "more than 1000 nodes");
    } else if (name == "bumps") {
        read.only_keys(shape, "shape", {"basis", "bumps", "flat_runs"});
        profile.basis = CurvatureProfile::Basis::bumps;
        const Json& bumps = read.array(read.member(shape, "shape", "bumps"), "shape.bumps");
        if (bumps.size() > 1000) read.fail("shape.bumps", "more than 1000 bumps");
        for (std::size_t i = 0; i < bumps.size(); ++i) {
            const std::string path = "shape.bumps[" + std::to_string(i) + "]";
            read.only_keys(bumps[i], path, {"at", "width", "height"});
            CurvatureProfile::Bump b;
            b.at = read.number_in(read.member(bumps[i], path, "at"), path + ".at", 0, 1,
                                  "a fraction of the circumference in [0, 1)");
            if (b.at >= 1) read.fail(path + ".at", "1 is out of range: a fraction of the circumference in [0, 1) (1 is 0)");
            b.width = read.number_in(read.member(bumps[i], path, "width"), path + ".width", 1e-6, 10,
                                     "a positive fraction of the circumference, from 1e-6 to 10");
            b.height = read.number(read.member(bumps[i], path, "height"), path + ".height");
            profile.bumps.push_back(b);
        }
    } else if (name == "threads") {
        profile.basis = CurvatureProfile::Basis::threads;
        const Json& threads = read.member(shape, "shape", "threads");
        if (!threads.is_array()) read.fail("shape.threads", "expected an array");
        for (std::size_t i = 0; i < threads.size(); ++i) {
            const std::string path = "shape.threads[" + std::to_string(i) + "]";
            if (!threads[i].is_object()) read.fail(path, "expected an object");
            for (const auto& [key, value] : threads[i].items())
                if (key != "at" && key != "length_ratio")
                    read.fail(path + "." + key, "unknown key (at, length_ratio)");
            ThreadTie t;
            t.at = read.number(read.member(threads[i], path, "at"), path + ".at");
            t.length_ratio =
                read.number(read.member(threads[i], path, "length_ratio"), path + ".length_ratio");
            profile.threads.push_back(t);
        }
        for (const auto& [key, value] : shape.items())
            if (key != "basis" && key != "threads")
                read.fail("shape." + key, "unknown key for the threads basis (basis, threads)");
    } else {
        read.fail("shape.basis", "unknown basis '" + name + "' (fourier, nodes, bumps or threads)");
    }
    if (shape.contains("flat_runs")) {
        const Json& runs = read.array(shape.at("flat_runs"), "shape.flat_runs");
        for (std::size_t i = 0; i < runs.size(); ++i) {
            const std::string path = "shape.flat_runs[" + std::to_string(i) + "]";
            read.only_keys(runs[i], path, {"at", "particles"});
            CurvatureProfile::FlatRun run;
            run.at = read.number_in(read.member(runs[i], path, "at"), path + ".at", 0, 1,
                                    "a fraction of the circumference in [0, 1)");
            if (run.at >= 1) read.fail(path + ".at", "1 is out of range: a fraction of the circumference in [0, 1) (1 is 0)");
            run.particles = static_cast<int>(
                read.whole_in(read.member(runs[i], path, "particles"), path + ".particles", 2, kMaxParticles));
            profile.flat_runs.push_back(run);
        }
    }
    if (const std::string problem = profile.validate(); !problem.empty()) read.fail("shape", problem);
    return profile;
}

}  // namespace

ShapeProblem parse_shape_part(const Json& document, const std::string& where) {
    const Reader read{where};
    read.object(document, "(top)");
    ShapeProblem problem;
    problem.name = where;
    if (document.contains("description"))
        problem.description = read.text(document.at("description"), "description");
    problem.spec.profile = parse_profile(read.member(document, "(top)", "shape"), read);
    if (document.contains("particles"))
        problem.particles = static_cast<int>(
            read.whole_in(document.at("particles"), "particles", 8, kMaxParticles));
    for (CurvatureProfile::FlatRun& run : problem.spec.profile.flat_runs) {
        if (run.particles > problem.particles - 8)
            read.fail("shape.flat_runs", "a run of " + std::to_string(run.particles) +
                                             " particles leaves fewer than 8 of the " +
                                             std::to_string(problem.particles) + " free to bend");
        run.of_particles = problem.particles;
    }
    if (document.contains("validity")) {
        const Json& v = document.at("validity");
        read.only_keys(v, "validity", {"self_gap_m", "yield_strain", "thickness_m", "rotate_to_rest"});
        if (v.contains("self_gap_m"))
            problem.spec.self_gap_m = read.number_in(v.at("self_gap_m"), "validity.self_gap_m", 0, 0.1,
                                                     "from 0 to 0.1 m");
        if (v.contains("yield_strain"))
            problem.spec.yield_strain = read.number_in(v.at("yield_strain"), "validity.yield_strain",
                                                       1e-9, 1, "positive, at most 1");
        if (v.contains("thickness_m"))
            problem.spec.thickness_m = read.number_in(v.at("thickness_m"), "validity.thickness_m",
                                                      1e-9, 0.01, "positive, at most 0.01 m");
        if (v.contains("rotate_to_rest"))
            problem.spec.rotate_to_rest = read.flag(v.at("rotate_to_rest"), "validity.rotate_to_rest");
    }
    if (document.contains("stored_energy_J"))
        problem.stored_energy_J = read.number_in(document.at("stored_energy_J"), "stored_energy_J",
                                                 kMinStoredEnergy_J, 100,
                                                 "from " + Reader::readable(kMinStoredEnergy_J) + " to 100 J");
    if (document.contains("preset")) problem.preset = read.object(document.at("preset"), "preset");
    if (document.contains("ring")) problem.ring = parse_ring(document.at("ring"), where);
    return problem;
}

ShapeProblem parse_shape_problem(const Json& document, const std::string& where) {
    const Reader read{where};
    // A shape file: what `ringjump optimize --out`, `fit-threads --out` and the presets hold,
    // nothing else ("optimum" and "fit" say how it was found).
    refuse_ring_keys_at_top(document, where);
    read.only_keys(document, "(top)",
                   {"description", "particles", "shape", "validity", "stored_energy_J", "preset", "optimum",
                    "fit", "ring"});
    if (document.contains("optimum")) read.object(document.at("optimum"), "optimum");
    if (document.contains("fit")) read.object(document.at("fit"), "fit");
    return parse_shape_part(document, where);
}

ShapeProblem load_shape_problem(const std::string& path) {
    return parse_shape_problem(read_json_file(path), path);
}

RingDescription ring_of_shape(const std::string& shape) {
    std::error_code error;
    const bool json_file = shape.size() > 5 && shape.compare(shape.size() - 5, 5, ".json") == 0 &&
                           std::filesystem::is_regular_file(shape, error);
    if (is_preset(shape) || !json_file) return {};
    return load_shape_problem(shape).ring;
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
        case CurvatureProfile::Basis::threads:
            shape["threads"] = Json::array();
            for (const auto& t : profile.threads)
                shape["threads"].push_back({{"at", t.at}, {"length_ratio", t.length_ratio}});
            break;
    }
    if (!profile.flat_runs.empty()) {
        shape["flat_runs"] = Json::array();
        for (const auto& r : profile.flat_runs)
            shape["flat_runs"].push_back({{"at", r.at}, {"particles", r.particles}});
    }
    return shape;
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
    ShapeProblem problem = parse_shape_problem(parse_json_strict(text, "problems/" + name + ".json"),
                                               "problems/" + name + ".json");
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
