#include <ringjump/optim/search/optimize_problem.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/model/version.hpp>

#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/embedded_problems.hpp>

namespace ringjump::optim {

namespace {

using Json = nlohmann::json;

using Reader = JsonReader;

std::vector<Variable> parse_variables(const Json& list, const Reader& read) {
    if (!list.is_array() || list.empty()) read.fail("variables", "expected a non-empty array");
    std::vector<Variable> variables;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string path = "variables[" + std::to_string(i) + "]";
        const Json& entry = list[i];
        read.only_keys(entry, path, {"name", "names", "lower", "upper"});
        if (!entry.contains("lower") || !entry.contains("upper"))
            read.fail(path, "needs lower and upper bounds");
        const double lower = read.number(entry.at("lower"), path + ".lower");
        const double upper = read.number(entry.at("upper"), path + ".upper");
        if (!(lower < upper)) read.fail(path, "lower must be below upper");
        std::vector<std::string> names;
        if (entry.contains("name")) names.push_back(read.text(entry.at("name"), path + ".name"));
        if (entry.contains("names")) {
            const Json& list_of_names = read.array(entry.at("names"), path + ".names");
            for (std::size_t k = 0; k < list_of_names.size(); ++k)
                names.push_back(read.text(list_of_names[k], path + ".names[" + std::to_string(k) + "]"));
        }
        if (names.empty()) read.fail(path, "needs a name or names");
        if (variables.size() + names.size() > 1000) read.fail(path, "more than 1000 variables");
        for (const std::string& n : names) variables.push_back({n, lower, upper});
    }
    return variables;
}

SearchSettings parse_search(const Json& search, const Reader& read) {
    SearchSettings s;
    read.object(search, "search");
    for (const auto& [key, value] : search.items()) {
        const std::string path = "search." + key;
        if (key == "global") s.global = read.text(value, path);
        else if (key == "local") s.local = read.text(value, path);
        else if (key == "evaluations") s.evaluations = read.whole_in(value, path, 10, kMaxEvaluations);
        else if (key == "local_share") s.local_share = read.number(value, path);
        else if (key == "starts") s.starts = static_cast<int>(read.whole_in(value, path, 1, kMaxStarts));
        else if (key == "seed") {
            const long seed = read.whole(value, path);
            if (seed < 0) read.fail(path, "must be non-negative");
            s.seed = static_cast<std::uint64_t>(seed);
        } else if (key == "threads") s.threads = static_cast<int>(read.whole_in(value, path, 0, 1000000));
        else if (key == "time_limit_s") {
            if (!value.is_null()) s.time_limit_s = read.number(value, path);
        } else if (key == "target") {
            if (!value.is_null()) s.target = read.number(value, path);
        } else read.fail(path, "unknown key");
    }
    try {
        validate(s);
    } catch (const InputError& e) {
        read.fail("search", e.what());
    }
    return s;
}

// Every constant a score depends on: the ring's whole description (its thickness, yield,
// segments and payloads too), the table's constants and gravity, so that a checkpoint's
// fingerprint tells one ring from another.
Json constants_json(const PhysicalConstants& c) {
    Json j = ring_section(c);
    for (const UserConstant& row : user_constants()) j[row.name] = row.value(c);
    j["gravity_m_per_s2"] = c.gravity_m_per_s2;
    return j;
}

// The "robust" part: the fit's draws into the objective, the fit's values as its nominal model.
ConstantsFile parse_robust(const Json& robust, const Reader& read, const std::string& where,
                           const std::string& command_file, OptimizeProblem& problem) {
    read.only_keys(robust, "robust", {"constants", "samples", "statistic", "q", "seed"});
    std::string path = command_file;
    if (robust.contains("constants")) {
        if (!command_file.empty())
            read.fail("robust.constants", "the problem names its fit; drop --constants (or this key)");
        const std::filesystem::path file = read.text(robust.at("constants"), "robust.constants");
        std::error_code error;
        const bool from_file = std::filesystem::is_regular_file(where, error);
        path = (file.is_absolute() || !from_file ? file : std::filesystem::path(where).parent_path() / file)
                   .lexically_normal().string();
    }
    if (path.empty())
        read.fail("robust", "name the fit: \"constants\": FILE here, or --constants FILE (calibrate --save)");
    ConstantsFile fit;
    try {
        fit = read_constants_file(path);
    } catch (const InputError& e) {
        read.fail("robust.constants", e.what());
    }
    if (!fit.posterior) read.fail("robust.constants", "'" + path + "' has no posterior to draw from");
    const int samples = robust.contains("samples")
                            ? static_cast<int>(read.whole_in(robust.at("samples"), "robust.samples", 2, 10000))
                            : 32;
    const std::uint64_t seed = robust.contains("seed")
                                   ? static_cast<std::uint64_t>(read.whole_in(robust.at("seed"), "robust.seed", 0, 1L << 52))
                                   : 1;
    RobustGoal goal;
    const std::string statistic = robust.contains("statistic") ? read.text(robust.at("statistic"), "robust.statistic") : "mean";
    if (statistic != "mean" && statistic != "quantile")
        read.fail("robust.statistic", "'" + statistic + "' is not mean or quantile");
    goal.quantile = statistic == "quantile";
    if (robust.contains("q")) {
        if (!goal.quantile) read.fail("robust.q", "a q needs \"statistic\": \"quantile\"");
        goal.q = read.number_in(robust.at("q"), "robust.q", 0, 1, "from 0 to 1");
    }
    for (const ModelSample& draw : sample_posterior(fit, samples, seed)) goal.draws.push_back(draw.constants);
    problem.objective.robust = std::move(goal);
    problem.objective.model = make_model(apply_constants(fit), problem.objective.model.particles);
    return fit;
}

}  // namespace

OptimizeProblem parse_optimize_problem(const Json& document, const std::string& where,
                                       const PhysicalConstants& constants,
                                       const std::string& constants_file) {
    const Reader read{where};
    refuse_ring_keys_at_top(document, where);
    read.only_keys(document, "(top)",
                   {"description", "objective", "level", "stored_energy_J", "particles", "shape",
                    "validity", "variables", "search", "simulation", "robust", "ring", "min_height_m"});
    for (const char* key : {"shape", "variables", "objective"})
        if (!document.contains(key)) read.fail("(top)", std::string("missing key '") + key + "'");
    OptimizeProblem problem;
    problem.name = where;
    problem.document = document;
    if (document.contains("description"))
        problem.description = read.text(document.at("description"), "description");

    const ShapeProblem shape = parse_shape_part(document, where);
    ShapeObjective& objective = problem.objective;
    objective.model = make_model(constants, shape.particles);
    objective.base = shape.spec;
    const bool has_level = document.contains("level");
    if (has_level == document.contains("stored_energy_J"))
        read.fail("(top)", "give a level or a stored_energy_J (one of them)");
    if (has_level) {
        problem.level = static_cast<int>(read.whole_in(document.at("level"), "level", 1, 3));
        try {
            objective.base.stored_energy_J = level_energy(*problem.level);
        } catch (const InputError& e) {
            read.fail("level", e.what());
        }
    } else {
        objective.base.stored_energy_J = *shape.stored_energy_J;  // checked by parse_shape_part
    }
    try {
        objective.goal = parse_goal(read.text(document.at("objective"), "objective"));
    } catch (const InputError& e) {
        read.fail("objective", e.what());
    }
    if (document.contains("min_height_m")) {
        if (objective.goal != Goal::distance)
            read.fail("min_height_m", "a height to reach is for the distance objective (the farthest jump at a height)");
        objective.min_height_m = read.number_in(document.at("min_height_m"), "min_height_m", 0, 100,
                                                "from 0 to 100 m");
    }
    objective.variables = parse_variables(document.at("variables"), read);
    if (document.contains("simulation")) {
        const Json& sim = read.object(document.at("simulation"), "simulation");
        for (const auto& [key, value] : sim.items()) {
            if (key == "dt_s") objective.run.dt_s = read.number(value, "simulation.dt_s");
            else if (key == "explore_dt_s")
                objective.explore_dt_s = read.number(value, "simulation.explore_dt_s");
            else if (key == "max_time_s") objective.run.max_time_s = read.number(value, "simulation.max_time_s");
            else read.fail("simulation." + key, "unknown key");
        }
        if (objective.run.dt_s && !(*objective.run.dt_s > 0))
            read.fail("simulation.dt_s", "must be positive");
        if (objective.explore_dt_s && !(*objective.explore_dt_s > 0))
            read.fail("simulation.explore_dt_s", "must be positive");
        if (!(objective.run.max_time_s > 0)) read.fail("simulation.max_time_s", "must be positive");
        for (const auto& [key, dt] : {std::pair{"dt_s", objective.run.dt_s},
                                      std::pair{"explore_dt_s", objective.explore_dt_s}})
            if (dt && objective.run.max_time_s / *dt > kMaxSteps)
                read.fail(std::string("simulation.") + key,
                          "max_time_s / " + std::string(key) + " = " + Reader::readable(objective.run.max_time_s / *dt) +
                              " steps, above the limit of " + Reader::readable(kMaxSteps) + " steps");
    }
    try {
        validate(objective);
    } catch (const InputError& e) {
        read.fail("variables", e.what());
    }
    if (document.contains("search")) problem.search = parse_search(document.at("search"), read);
    problem.search.fingerprint = search_fingerprint(document, constants);
    if (document.contains("robust")) {
        const ConstantsFile fit = parse_robust(document.at("robust"), read, where, constants_file, problem);
        // The search's path depends on the draws: the fit's values and covariance.
        problem.search.fingerprint["constants"] = constants_json(problem.objective.model.constants);
        problem.search.fingerprint["robust_fit"] = constants_file_json(fit);
    }
    return problem;
}

Json read_optimize_document(const std::string& name_or_path) {
    std::error_code error;
    if (!std::filesystem::exists(name_or_path, error)) {
        if (const char* text = embedded_problem_text(name_or_path);
            text && name_or_path.rfind("optimize-", 0) == 0)
            return parse_json_strict(text, "problems/" + name_or_path + ".json");
        throw InputError("problem '" + name_or_path + "': no such file or embedded problem "
                         "(embedded: optimize-level1, optimize-level2, optimize-level3)");
    }
    return read_json_file(name_or_path);
}

Json search_fingerprint(const Json& document, const PhysicalConstants& constants) {
    Json fingerprint = document;
    fingerprint.erase("description");
    if (fingerprint.contains("search") && fingerprint["search"].is_object())
        for (const char* key : {"threads", "time_limit_s", "target"}) fingerprint["search"].erase(key);
    fingerprint["constants"] = constants_json(constants);
    return fingerprint;
}

// The dish preset at the objective's energy, particle count and step: the shape to beat.
Scene dish_scene(const ShapeObjective& objective) {
    ShapeSpec spec = preset_problem("dish").spec;
    spec.stored_energy_J = objective.base.stored_energy_J;
    return {objective.model, make_shape(objective.model, spec, "the dish")};
}

nlohmann::ordered_json optimum_shape_file(const OptimizeProblem& problem, const SearchResult& result,
                                          const Outcome& dish) {
    using Json = nlohmann::ordered_json;
    const ShapeObjective& objective = problem.objective;
    const ShapeSpec spec = objective.spec_at(result.best_x);
    Json parameters = Json::object();
    for (int i = 0; i < objective.dimension(); ++i)
        parameters[objective.variables[i].name] = result.best_x(i);
    Json file;
    file["description"] = std::string("The best shape found by ringjump optimize for '") +
                          problem.name + "' (" + goal_name(objective.goal) + ")";
    file["particles"] = objective.model.particles;
    file["stored_energy_J"] = spec.stored_energy_J;
    file["shape"] = profile_to_json(spec.profile);
    // The limits as the search applied them (the ring's where the problem set none), and the ring
    // itself when it is not the paper's, so that the file runs again on the ring it was made for.
    const ShapeLimits limits = shape_limits(spec, objective.model);
    file["validity"] = {{"self_gap_m", limits.self_gap_m},
                        {"yield_strain", limits.yield_strain},
                        {"thickness_m", limits.thickness_m},
                        {"rotate_to_rest", spec.rotate_to_rest}};
    if (!is_paper_ring(objective.model.constants)) file["ring"] = ring_section(objective.model.constants);
    const StartResult& best_start = result.starts[result.best_start];
    file["optimum"] = {
        {"problem", problem.name},
        {"objective", goal_name(objective.goal)},
        {"score", result.best.score},
        {"parameters", parameters},
        {"outcome", outcome_json(result.best.outcome)},
        {"dish", outcome_json(dish)},
        {"height_over_dish", result.best.outcome.apex_height_m / dish.apex_height_m},
        {"found_by", best_start.found_by},
        {"start", result.best_start},
        {"seed", problem.search.seed},
        {"search", {{"global", problem.search.global},
                    {"local", problem.search.local},
                    {"evaluations_per_start", problem.search.evaluations},
                    {"starts", problem.search.starts}}},
        {"evaluations", result.evaluations},
        {"made_by", "ringjump optimize (" + provenance() + ")"}};
    if (objective.robust && !result.best.draw_goals.empty()) {
        // The best shape's goal over the draws: what the score summarises, and its spread.
        std::vector<double> sorted = result.best.draw_goals;
        std::sort(sorted.begin(), sorted.end());
        double sum = 0;
        for (double g : sorted) sum += g;
        const Json& r = problem.document.at("robust");
        file["optimum"]["robust"] = {
            {"statistic", objective.robust->quantile ? "quantile" : "mean"},
            {"q", objective.robust->quantile ? Json(objective.robust->q) : Json(nullptr)},
            {"samples", sorted.size()},
            {"seed", r.contains("seed") ? r.at("seed") : Json(1)},
            {"mean", sum / static_cast<double>(sorted.size())},
            {"q05", quantile_of_sorted(sorted, 0.05)},
            {"q10", quantile_of_sorted(sorted, 0.10)},
            {"q50", quantile_of_sorted(sorted, 0.50)},
            {"q95", quantile_of_sorted(sorted, 0.95)},
            {"draws", result.best.draw_goals}};
    }
    return file;
}

void write_trace(const std::string& path, const SearchResult& result) {
    std::ostringstream out;
    out << "start,evaluation,score,best_score,valid,unstable,wall_s,explored\n";
    for (const StartResult& s : result.starts) {
        double best = -std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < s.records.size(); ++i) {
            const Record& r = s.records[i];
            best = std::max(best, r.score);
            char line[200];
            std::snprintf(line, sizeof line, "%d,%zu,%.9g,%.9g,%d,%d,%.6f,%d\n", s.start, i + 1,
                          r.score, best, r.valid, r.unstable, r.wall_s, r.explored);
            out << line;
        }
    }
    write_file_atomically(path, out.str());
}

}  // namespace ringjump::optim
