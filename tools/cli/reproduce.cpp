// `ringjump reproduce`: the paper's 12 scenes beside Tables I and II; `ringjump fit-presets`:
// the rule that fixes each preset's one free parameter.

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <memory>
#include <sstream>
#include <vector>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"
#include <ringjump/sim/io/embedded_problems.hpp>

namespace ringjump::commands {

namespace {

using Json = nlohmann::ordered_json;

// Observed take-off times of the high-speed videos (Section III; NOTES item 10).
double observed_takeoff_s(const std::string& shape) {
    if (shape == "cap") return 17e-3;
    if (shape == "dish") return 13e-3;
    return 12e-3;  // cup, peanut
}

struct Row {
    PaperRow paper;
    Outcome outcome;
    std::optional<optim::Prediction> band;  // over the fit's posterior (--constants)
};

bool inside_band(const Row& r) {
    return r.band && r.paper.experiment_m >= r.band->q05_m && r.paper.experiment_m <= r.band->q95_m;
}

// Each scene over the posterior of the constants file: the same draws for every scene.
void add_bands(std::vector<Row>& rows, const ConstantsFile& file, const ReproduceOptions& options) {
    optim::PredictSettings settings;
    settings.samples = options.samples;
    settings.seed = static_cast<std::uint64_t>(options.seed);
    settings.run.dt_s = options.dt_s;
    for (Row& r : rows) {
        SceneRequest request;
        request.shape = r.paper.shape;
        request.level = r.paper.level;
        r.band = optim::predict(request, file, settings);
        std::cerr << "." << std::flush;
    }
    std::cerr << "\n";
}

void write_bands(std::ostream& md, const std::vector<Row>& rows, const ReproduceOptions& options) {
    if (rows.empty() || !rows.front().band) return;
    int inside = 0, failed = 0;
    md << "\n## Predicted heights with the fit's uncertainty\n\n"
       << "Each scene over " << options.samples << " draws (seed " << options.seed
       << ") of the posterior in `" << options.bands
       << "` (`ringjump predict`): the constants and dent widths drawn together, as fitted. The "
          "band is the 5 % to 95 % quantiles of the simulated apex.\n\n"
       << "| shape | level | measured [mm] | at the fitted values [mm] | mean [mm] | std. dev. [mm] | "
          "90 % band [mm] | measured inside |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const Row& r : rows) {
        const optim::Prediction& b = *r.band;
        inside += inside_band(r);
        failed += b.failed;
        char line[300];
        std::snprintf(line, sizeof line, "| %s | %d | %.0f | %.0f | %.0f | %.0f | %.0f to %.0f | %s |\n",
                      r.paper.shape.c_str(), r.paper.level, r.paper.experiment_m * 1e3, b.nominal_m * 1e3,
                      b.mean_m * 1e3, b.std_m * 1e3, b.q05_m * 1e3, b.q95_m * 1e3, inside_band(r) ? "yes" : "no");
        md << line;
    }
    md << "\n**" << inside << " of " << rows.size() << " measured heights fall inside their 90 % band**";
    if (failed) md << " (" << failed << " draws over the scenes could not be simulated and are left out)";
    md << ". The fit was made to these same heights, so this is a check of the fit's "
          "uncertainty in sample, not a test on new data. The band is the constants' uncertainty "
          "alone: a measured height also scatters between repeated jumps (the fit's sigma, 5 % of "
          "the height by default), which the band does not add.\n";
}

// The step of every scene: --dt, or the default step of the scenes' model (one for all twelve:
// the same ring and constants, only the shapes differ).
double resolved_step(const ReproduceOptions& options) {
    return options.dt_s.value_or(default_time_step(make_model(options.constants.choose().physical, 64)));
}

Outcome simulate_preset(const ShapeProblem& problem, double energy_J, double dt_s,
                        const PhysicalConstants& constants = {}) {
    const Model model = make_model(constants, problem.particles);
    ShapeSpec spec = problem.spec;
    spec.stored_energy_J = energy_J;
    RunOptions options;
    options.dt_s = dt_s;
    return simulate({model, make_shape(model, spec, problem.name)}, options);
}

std::vector<Row> run_scenes(double dt_s, int threads, const ConstantsChoice& choice) {
    const ChosenConstants chosen = choice.choose();
    const PhysicalConstants& constants = chosen.physical;
    std::vector<Row> rows;
    std::vector<ShapeProblem> problems;
    for (const PaperRow& p : paper_table()) {
        rows.push_back({p, {}, std::nullopt});
        problems.push_back(preset_problem(p.shape));
        if (const auto w = chosen.shape_widths.find(p.shape); w != chosen.shape_widths.end())
            apply_fitted_width(problems.back().spec, w->second, p.shape);
    }
    // Each scene is independent and written to its own slot: the same numbers on any thread
    // count.
    std::vector<std::string> errors(rows.size());
    const int count = static_cast<int>(rows.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? threads : omp_get_max_threads())
    for (int i = 0; i < count; ++i) {
        try {
            rows[i].outcome = simulate_preset(problems[i], rows[i].paper.stored_energy_J, dt_s, constants);
        } catch (const std::exception& e) {
            errors[i] = e.what();
        }
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (!errors[i].empty()) throw InputError(rows[i].paper.shape + " level " +
                                                 std::to_string(rows[i].paper.level) + ": " + errors[i]);
        if (rows[i].outcome.status != RunStatus::ok)
            throw UnstableError(rows[i].paper.shape + " level " +
                                     std::to_string(rows[i].paper.level) +
                                     " went unstable: " + rows[i].outcome.message);
    }
    return rows;
}

double relative(double ours, double theirs) { return (ours - theirs) / theirs; }

const Row& find(const std::vector<Row>& rows, const std::string& shape, int level) {
    for (const Row& r : rows)
        if (r.paper.shape == shape && r.paper.level == level) return r;
    throw std::logic_error("no row " + shape);
}

// The paper's findings, checked on our numbers.
struct Checks {
    bool order_level3 = false, order_level2 = false, order_level1 = false;
    double dish_over_cap_level3 = 0;
    int within_15_percent = 0;
    // The level-3 rows whose preset was fitted to the paper's simulation (dish, peanut): how far
    // from it the worse of them is, relative.
    double fitted_level3_error = 0;
    int takeoff_within_factor = 0;  // level 3 scenes whose take-off is within 1.5x of observed
};

Checks check(const std::vector<Row>& rows) {
    Checks c;
    auto h = [&](const char* s, int level) { return find(rows, s, level).outcome.apex_height_m; };
    c.order_level3 = h("dish", 3) > h("peanut", 3) && h("peanut", 3) > h("cup", 3) && h("cup", 3) > h("cap", 3);
    c.order_level2 = h("dish", 2) > h("peanut", 2) && h("peanut", 2) > h("cup", 2) && h("cup", 2) > h("cap", 2);
    c.order_level1 = h("dish", 1) > h("peanut", 1) && h("peanut", 1) > h("cup", 1) && h("peanut", 1) > h("cap", 1);
    c.dish_over_cap_level3 = h("dish", 3) / h("cap", 3);
    for (const Row& r : rows) {
        if (std::abs(relative(r.outcome.apex_height_m, r.paper.paper_simulation_m)) <= 0.15) ++c.within_15_percent;
        if (r.paper.level == 3 && (r.paper.shape == "dish" || r.paper.shape == "peanut"))
            c.fitted_level3_error = std::max(
                c.fitted_level3_error, std::abs(relative(r.outcome.apex_height_m, r.paper.paper_simulation_m)));
        if (r.paper.level == 3) {
            const double ratio = r.outcome.takeoff_time_s / observed_takeoff_s(r.paper.shape);
            if (r.outcome.took_off && ratio <= 1.5 && ratio >= 1 / 1.5) ++c.takeoff_within_factor;
        }
    }
    return c;
}

std::string preset_rule(const std::string& shape) {
    const Json preset = Json::parse(embedded_problem_text(shape)).value("preset", Json::object());
    return preset.value("rule", std::string("(none stated)"));
}

void write_results(const std::vector<Row>& rows, const Checks& c, const ReproduceOptions& options) {
    const std::string& dir = options.results_dir;
    const double dt_s = resolved_step(options);
    const std::string constants = options.constants.describe();
    std::ostringstream csv;
    csv << "# made by: ringjump reproduce (" << provenance() << "; dt = " << dt_s << " s, N = 64; " << constants << ")\n"
        << "shape,level,stored_energy_J,apex_height_m,paper_simulation_m,experiment_m,"
           "error_vs_paper_simulation,error_vs_experiment,takeoff_time_s,observed_takeoff_s,"
           "conversion,conversion_paper,paper_conversion\n";
    for (const Row& r : rows) {
        const Outcome& o = r.outcome;
        char line[400];
        std::snprintf(line, sizeof line, "%s,%d,%.4f,%.6f,%.3f,%.3f,%.4f,%.4f,%.5f,%.3f,%.4f,%.4f,%.3f\n",
                      r.paper.shape.c_str(), r.paper.level, r.paper.stored_energy_J,
                      o.apex_height_m, r.paper.paper_simulation_m, r.paper.experiment_m,
                      relative(o.apex_height_m, r.paper.paper_simulation_m),
                      relative(o.apex_height_m, r.paper.experiment_m), o.takeoff_time_s,
                      observed_takeoff_s(r.paper.shape), o.conversion, o.conversion_paper,
                      r.paper.paper_conversion);
        csv << line;
    }

    write_file_atomically(dir + "/reproduction.csv", csv.str());
    std::ostringstream md;
    md << "# Reproduction of the paper's Tables I and II\n\n"
       << "Made by `ringjump reproduce` (" << provenance() << "; N = 64, dt = " << dt_s << " s, " << constants << "; "
       << "presets from `problems/`). Heights are of the centre of gravity at the apex.\n\n"
       << "![heights](reproduction.png)\n\n"
       << "| shape | level | dU [J] | ours [mm] | paper sim. [mm] | experiment [mm] | vs paper sim. | "
          "vs experiment | take-off [ms] (observed) | conversion | paper conv. (ours / Table II) |\n"
       << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const Row& r : rows) {
        const Outcome& o = r.outcome;
        char line[400];
        std::snprintf(line, sizeof line,
                      "| %s | %d | %.4f | %.0f | %.0f | %.0f | %+.1f %% | %+.1f %% | %.1f (%s) | %.1f %% | %.1f %% / %.1f %% |\n",
                      r.paper.shape.c_str(), r.paper.level, r.paper.stored_energy_J,
                      o.apex_height_m * 1e3, r.paper.paper_simulation_m * 1e3,
                      r.paper.experiment_m * 1e3,
                      100 * relative(o.apex_height_m, r.paper.paper_simulation_m),
                      100 * relative(o.apex_height_m, r.paper.experiment_m),
                      o.takeoff_time_s * 1e3,
                      r.paper.level == 3 ? std::to_string(static_cast<int>(observed_takeoff_s(r.paper.shape) * 1e3)).c_str() : "-",
                      100 * o.conversion, 100 * o.conversion_paper, 100 * r.paper.paper_conversion);
        md << line;
    }
    md << "\n## The paper's findings in our model\n\n"
       << "- Level 3, dish > peanut > cup > cap: " << (c.order_level3 ? "holds" : "**does not hold**") << "\n"
       << "- Level 2, dish > peanut > cup > cap: " << (c.order_level2 ? "holds" : "**does not hold**") << "\n"
       << "- Level 1, dish > peanut > cup and cap: " << (c.order_level1 ? "holds" : "**does not hold**") << "\n"
       << "- Level 3, dish over cap: " << std::setprecision(3) << c.dish_over_cap_level3
       << " (paper: 2.56)\n"
       << "- Within 15 % of the paper's simulated height: " << c.within_15_percent << " of 12\n"
       << "- Level-3 take-off within a factor 1.5 of the observed time: " << c.takeoff_within_factor << " of 4\n"
       << "\n## Where and why we differ\n\n"
       << "Scenes more than 15 % from the paper's simulated height:";
    for (const Row& r : rows) {
        const double e = relative(r.outcome.apex_height_m, r.paper.paper_simulation_m);
        if (std::abs(e) > 0.15)
            md << " " << r.paper.shape << " " << r.paper.level << " (" << std::showpos
               << std::setprecision(3) << 100 * e << std::noshowpos << " %);";
    }
    md << "\n\n"
       << "- *Shape detail.* The paper's shapes are known only from words; in this model a dent's "
          "width alone changes a jump by a factor of two or more over the valid range (narrower dents jump lower: the bending damper "
          "eats short-wavelength curvature, NOTES item 11), so each preset's one parameter is "
          "fitted at level 3 and everything else is a prediction.\n"
       << "- *The cap* cannot jump as low as the paper's cap without a dent sharper than the "
          "strip can take: at the yield strain (" << kDefaultYieldStrain
       << ") it still jumps higher than the paper's at every level. The cup is the same profile "
          "upside down and sits at the same limit; at level 3 it matches.\n"
       << "- *Levels 1 and 2* use the width fitted at level 3. The paper's rings were held in "
          "shape by hand-tied threads at each level and need not keep one dent width; our cap "
          "and cup fall more slowly with energy than the paper's, the dish a little faster.\n"
       << "- Against the *experiment* the paper's own simulation misses by up to 16 % (NOTES "
          "item 8); we are compared with its simulation because that is the model we share.\n"
       << "\n## How the presets were chosen\n\n"
       << "The paper's figures are missing, so each preset is a curvature profile that matches the "
          "paper's words (NOTES item 10) with one free parameter, fixed once by a stated rule "
          "(`ringjump fit-presets`); levels 1 and 2 are then predictions.\n\n";
    for (const std::string& s : paper_shapes()) md << "- **" << s << "**: " << preset_rule(s) << "\n";
    md << "\n## Conversions\n\n"
       << "`conversion` is the physical M g (h_apex - h_start) / dU; the paper's Table II equals "
          "h_apex x 63.8 mN / dU (NOTES item 3), which we also report for comparison "
          "(`paper conv.`).\n";
    write_bands(md, rows, options);
    write_file_atomically(dir + "/reproduction.md", md.str());
    draw_figure("plot_reproduction.py", {dir + "/reproduction.csv", dir + "/reproduction.png"});
}

}  // namespace

int reproduce(const ReproduceOptions& options) {
    if (options.threads < 0) throw InputError("--threads " + std::to_string(options.threads) + ": must be 0 (all cores) or more");
    prepare_output_folder(options.results_dir, "--results");
    if (options.samples < 1 || options.samples > optim::kMaxSamples)
        throw InputError("--samples " + std::to_string(options.samples) + ": must be from 1 to " +
                         std::to_string(optim::kMaxSamples));
    if (options.threads > 0) omp_set_num_threads(capped_threads(options.threads));
    std::optional<ConstantsFile> bands;  // read before the work
    if (!options.bands.empty()) {
        bands = read_constants_file(options.bands);
        if (!bands->posterior) throw InputError("--bands " + options.bands + ": the file has no posterior to draw from");
    }
    std::vector<Row> rows = run_scenes(resolved_step(options), capped_threads(options.threads), options.constants);
    if (bands) add_bands(rows, *bands, options);
    const Checks c = check(rows);
    if (options.json) {
        Json out;
        out["rows"] = Json::array();
        for (const Row& r : rows)
            out["rows"].push_back({{"shape", r.paper.shape},
                                   {"level", r.paper.level},
                                   {"stored_energy_J", r.paper.stored_energy_J},
                                   {"apex_height_m", r.outcome.apex_height_m},
                                   {"takeoff_time_s", r.outcome.took_off ? Json(r.outcome.takeoff_time_s) : Json(nullptr)},
                                   {"conversion", r.outcome.conversion},
                                   {"conversion_paper", r.outcome.conversion_paper},
                                   {"paper_simulation_m", r.paper.paper_simulation_m},
                                   {"experiment_m", r.paper.experiment_m},
                                   {"paper_conversion", r.paper.paper_conversion},
                                   {"wall_time_s", r.outcome.wall_time_s}});
        for (std::size_t i = 0; i < rows.size(); ++i)
            if (const auto& b = rows[i].band)
                out["rows"][i]["prediction"] = {{"nominal_m", b->nominal_m}, {"mean_m", b->mean_m},
                                                {"std_m", b->std_m},         {"q05_m", b->q05_m},
                                                {"q50_m", b->q50_m},         {"q95_m", b->q95_m},
                                                {"failed", b->failed},       {"experiment_inside_90", inside_band(rows[i])}};
        out["checks"] = {{"order_level3", c.order_level3},
                         {"order_level2", c.order_level2},
                         {"order_level1", c.order_level1},
                         {"dish_over_cap_level3", c.dish_over_cap_level3},
                         {"within_15_percent_of_paper_simulation", c.within_15_percent},
                         {"fitted_level3_relative_error", c.fitted_level3_error},
                         {"takeoff_within_factor_1_5_level3", c.takeoff_within_factor}};
        std::cout << out.dump(2) << "\n";
    } else {
        std::printf("shape   level  dU [J]   ours [mm]  paper sim  experiment  vs sim   take-off [ms]  conversion  paper conv (ours/Table II)\n");
        for (const Row& r : rows)
            std::printf("%-7s %5d  %.4f  %9.0f  %9.0f  %10.0f  %+6.1f%%  %8.1f       %6.1f %%    %5.1f %% / %4.1f %%\n",
                        r.paper.shape.c_str(), r.paper.level, r.paper.stored_energy_J,
                        r.outcome.apex_height_m * 1e3, r.paper.paper_simulation_m * 1e3,
                        r.paper.experiment_m * 1e3,
                        100 * relative(r.outcome.apex_height_m, r.paper.paper_simulation_m),
                        r.outcome.takeoff_time_s * 1e3, 100 * r.outcome.conversion,
                        100 * r.outcome.conversion_paper, 100 * r.paper.paper_conversion);
        std::printf("\norders: level 3 %s, level 2 %s, level 1 %s; dish/cap at level 3 %.2f; "
                    "%d of 12 within 15 %% of the paper's simulation; %d of 4 take-offs within 1.5x\n",
                    c.order_level3 ? "hold" : "FAIL", c.order_level2 ? "hold" : "FAIL",
                    c.order_level1 ? "hold" : "FAIL", c.dish_over_cap_level3, c.within_15_percent,
                    c.takeoff_within_factor);
        if (rows.front().band) {
            int inside = 0;
            for (const Row& r : rows) inside += inside_band(r);
            std::printf("bands: %d of 12 measured heights fall inside their 90 %% band (%d draws of %s)\n",
                        inside, options.samples, options.bands.c_str());
        }
    }
    if (!options.results_dir.empty()) {
        write_results(rows, c, options);
        if (!options.json)
            std::cout << "wrote " << options.results_dir << "/reproduction.md and reproduction.csv\n";
    }
    return 0;
}

void setup_reproduce(CLI::App& app) {
    auto o = std::make_shared<ReproduceOptions>();
    CLI::App* command = app.add_subcommand(
        "reproduce", "the paper's 12 scenes beside its Tables I and II (OpenMP across scenes)");
    command->add_flag("--json", o->json, "print one JSON object with a row per scene");
    add_constants_file(*command, o->constants.file);
    command->add_option("--results", o->results_dir,
                        "folder for reproduction.md/.csv ('' to write nothing)")
        ->capture_default_str();
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    command->add_option("--dt", o->dt_s, "time step [s] (default: the model's own, as simulate)");
    command->add_option("--bands", o->bands,
                        "a fit's constants file: each scene's 90 % band over its posterior");
    command->add_option("--samples", o->samples, "posterior draws for --bands")
        ->capture_default_str();
    command->add_option("--seed", o->seed, "seed of the draws")->check(seed_range())->capture_default_str();
    examples(*command, {"reproduce", "reproduce --json --results ''",
                        "reproduce --constants fit.json --bands fit.json"});
    on_run(*command, [o] { return reproduce(*o); });
}

}  // namespace ringjump::commands

namespace ringjump::commands {

namespace {

void set_width(ShapeProblem& problem, double width) {
    for (CurvatureProfile::Bump& b : problem.spec.profile.bumps) b.width = width;
}

// Valid at every resolution the studies use, not only at the preset's own N: a dent at the
// elastic limit at N = 64 may pass it at N = 256, where the sampled peak curvature is higher.
bool valid_at(const ShapeProblem& problem, double width, double energy_J) {
    ShapeProblem p = problem;
    set_width(p, width);
    p.spec.stored_energy_J = energy_J;
    for (int particles : {32, 64, 128, 256})
        if (!build_shape(make_model(PhysicalConstants{}, particles), p.spec).validity.valid())
            return false;
    return true;
}

// The rule is applied at a step fine enough that the answer is the model's, not the step's:
// at 1e-5 s the apex can jump by 2e-3 where a contact event appears or vanishes.
constexpr double kFitStep_s = 2.5e-6;

double level3_height(const ShapeProblem& problem, double width) {
    ShapeProblem p = problem;
    set_width(p, width);
    const Outcome o = simulate_preset(p, level_energy(3), kFitStep_s);
    if (o.status != RunStatus::ok) throw UnstableError(problem.name + ": " + o.message);
    return o.apex_height_m;
}

double round_to(double value, int digits) {
    const double scale = std::pow(10.0, digits - 1 - std::floor(std::log10(std::abs(value))));
    return std::round(value * scale) / scale;
}

struct Fit {
    double width = 0, height_m = 0, target_m = 0;
    bool at_elastic_limit = false;
};

// The rule: the dent width at which level 3 jumps as high as the paper's simulation; where the
// family cannot jump that low without bending past the elastic limit, the narrowest dent the
// strip takes at level 3 (the lowest jump this family can make).
Fit fit_width(const ShapeProblem& problem, double target_m) {
    const double energy = level_energy(3);
    double lo = 0.01, hi = 0.12;  // fractions of the circumference
    if (!valid_at(problem, hi, energy)) throw InputError(problem.name + ": invalid even at width 0.12");
    for (int i = 0; i < 30; ++i) {  // narrowest valid width
        const double mid = 0.5 * (lo + hi);
        (valid_at(problem, mid, energy) ? hi : lo) = mid;
    }
    Fit fit;
    fit.target_m = target_m;
    const double narrowest = round_to(hi * 1.0005, 4);  // just inside the limit, rounded up
    if (level3_height(problem, narrowest) >= target_m) {
        fit.width = narrowest;
        fit.at_elastic_limit = true;
    } else {
        lo = narrowest;
        hi = 0.12;
        if (level3_height(problem, hi) < target_m)
            throw InputError(problem.name + ": cannot reach the paper's height below width 0.12");
        for (int i = 0; i < 24; ++i) {
            const double mid = 0.5 * (lo + hi);
            (level3_height(problem, mid) < target_m ? lo : hi) = mid;
        }
        fit.width = round_to(0.5 * (lo + hi), 6);
    }
    fit.height_m = level3_height(problem, fit.width);
    return fit;
}

}  // namespace

int fit_presets(const FitPresetsOptions& options) {
    const std::vector<std::string>& shapes = paper_shapes();
    std::vector<ShapeProblem> problems;
    std::vector<double> targets;
    for (const std::string& s : shapes) {
        problems.push_back(load_shape_problem(options.problems_dir + "/" + s + ".json"));
        problems.back().name = s;
        for (const PaperRow& r : paper_table())
            if (r.shape == s && r.level == 3) targets.push_back(r.paper_simulation_m);
    }
    std::vector<Fit> fits(shapes.size());
    std::vector<std::string> errors(shapes.size());
    const int count = static_cast<int>(shapes.size());
#pragma omp parallel for schedule(dynamic) num_threads(options.threads > 0 ? capped_threads(options.threads) : omp_get_max_threads())
    for (int i = 0; i < count; ++i) {
        try {
            fits[i] = fit_width(problems[i], targets[i]);
        } catch (const std::exception& e) {
            errors[i] = e.what();
        }
    }
    for (int i = 0; i < count; ++i) {
        if (!errors[i].empty()) throw InputError(errors[i]);
        const std::string path = options.problems_dir + "/" + shapes[i] + ".json";
        (void)read_json_file(path);  // strictly, with the file named in any error
        std::ifstream in(path);
        Json document = Json::parse(in);  // again, keeping the keys' order
        set_width(problems[i], fits[i].width);
        document["shape"] = profile_to_json(problems[i].spec.profile);
        std::ostringstream rule;
        rule.precision(4);
        if (fits[i].at_elastic_limit)
            rule << "dent width " << fits[i].width
                 << ": the narrowest the strip takes at level 3 without passing its yield strain at N = 32 to 256 "
                    "(narrower dents jump lower); level 3 then jumps (at dt = 2.5e-6 s) "
                 << fits[i].height_m * 1e3 << " mm, above the paper's simulated "
                 << fits[i].target_m * 1e3 << " mm, which this family cannot reach";
        else
            rule << "dent width " << fits[i].width
                 << ", chosen so that level 3 (at dt = 2.5e-6 s) jumps as high as the paper's simulation ("
                 << fits[i].target_m * 1e3 << " mm; ours " << fits[i].height_m * 1e3 << " mm)";
        document["preset"] = {{"parameter", "width of the dents (fraction of the circumference)"},
                              {"rule", rule.str()},
                              {"level3_apex_mm", std::round(fits[i].height_m * 1e4) / 10},
                              {"made_by", "ringjump fit-presets (" + provenance() + ")"}};
        write_file_atomically(path, document.dump(2) + "\n");
        std::cout << shapes[i] << ": " << rule.str() << "\n";
    }
    std::cout << "rewrote the presets in " << options.problems_dir
              << "/; rebuild to embed them, then run `ringjump reproduce`\n";
    return 0;
}

void setup_fit_presets(CLI::App& app) {
    auto o = std::make_shared<FitPresetsOptions>();
    CLI::App* command = app.add_subcommand(
        "fit-presets", "apply the stated rule that fixes each preset's one free parameter, "
                       "rewriting problems/*.json");
    command->add_option("--problems", o->problems_dir, "the problems folder")->capture_default_str();
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    examples(*command, {"fit-presets --problems problems", "fit-presets --problems my-problems --threads 2"});
    on_run(*command, [o] { return fit_presets(*o); });
}

}  // namespace ringjump::commands
