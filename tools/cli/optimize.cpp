// `ringjump optimize`: the shape search of a problem file, its best shape beside the dish at the
// same stored energy, and the files a user keeps (the optimum as a shape file, the trace).

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <memory>
#include <sstream>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/optim/search/search.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

using Json = nlohmann::ordered_json;
using namespace ringjump::optim;

// The signal that stopped the search (0: none). A cluster's scheduler sends SIGTERM at its time
// limit, a user SIGINT (Ctrl-C): both stop at the next evaluation and save the checkpoint.
volatile std::sig_atomic_t received_signal = 0;

extern "C" void on_interrupt(int signal_number) {
    received_signal = signal_number;
    stop_requested() = true;
    std::signal(signal_number, SIG_DFL);  // a second signal ends the program at once
}

// The problem document with the command line's overrides written into it, so that the
// checkpoint's fingerprint sees them.
nlohmann::json document_with_overrides(const OptimizeOptions& o) {
    nlohmann::json document = read_optimize_document(o.problem);
    if (!document.is_object()) throw InputError(o.problem + ": expected a JSON object");
    // Checked here, where the option's name is known (the problem's reader would name the key).
    if (o.evaluations && (*o.evaluations < 10 || *o.evaluations > kMaxEvaluations))
        throw InputError("--evals " + std::to_string(*o.evaluations) + ": must be from 10 to " +
                         std::to_string(kMaxEvaluations) + " (evaluations per start)");
    if (o.starts && (*o.starts < 1 || *o.starts > kMaxStarts))
        throw InputError("--starts " + std::to_string(*o.starts) + ": must be from 1 to " +
                         std::to_string(kMaxStarts));
    if (o.seed && *o.seed < 0) throw InputError("--seed " + std::to_string(*o.seed) + ": must be non-negative");
    if (o.threads < 0) throw InputError("--threads " + std::to_string(o.threads) + ": must be 0 (all cores) or more");
    if (o.time_limit_s && !(*o.time_limit_s > 0))
        throw InputError("--time-limit: must be positive");
    if (document.contains("search") && !document["search"].is_object())
        throw InputError(o.problem + ": search: expected an object, found " + document["search"].dump());
    nlohmann::json& search = document["search"];
    if (!search.is_object()) search = nlohmann::json::object();
    if (o.objective) document["objective"] = *o.objective;
    if (o.min_height_m) document["min_height_m"] = *o.min_height_m;
    if (o.global) search["global"] = *o.global;
    if (o.local) search["local"] = *o.local;
    if (o.evaluations) search["evaluations"] = *o.evaluations;
    if (o.starts) search["starts"] = *o.starts;
    if (o.seed) search["seed"] = *o.seed;
    return document;
}

Json coordinates_json(const Points& x) {
    Json xy = Json::array();
    for (Eigen::Index k = 0; k < x.cols(); ++k) xy.push_back({x(0, k), x(1, k)});
    return xy;
}

void print_summary(const OptimizeProblem& problem, const SearchResult& result, const Outcome& dish) {
    const ShapeObjective& objective = problem.objective;
    const Outcome& best = result.best.outcome;
    const SearchSettings& s = problem.search;
    std::printf("problem      %s: %s\n", problem.name.c_str(), problem.description.c_str());
    std::printf("objective    %s at %.4g J stored, N = %d, dt = %.3g s; %d variables\n",
                goal_name(objective.goal), objective.base.stored_energy_J,
                objective.model.particles,
                objective.run.dt_s.value_or(default_time_step(objective.model)), objective.dimension());
    std::printf("search       %s then %s, %ld evaluations per start, %d starts, seed %lu\n",
                s.global.c_str(), s.local.c_str(), s.evaluations, s.starts,
                static_cast<unsigned long>(s.seed));
    if (objective.explore_dt_s)
        std::printf("             %s explores at dt = %.3g s, %s polishes at the step above\n",
                    s.global.c_str(), *objective.explore_dt_s, s.local.c_str());
    std::printf("\n              apex [mm]  take-off [ms]  conversion  paper conv.\n");
    auto row = [](const char* label, const Outcome& o) {
        std::printf("  %-10s %9.1f  %13.2f  %8.1f %%  %9.1f %%\n", label, o.apex_height_m * 1e3,
                    o.took_off ? o.takeoff_time_s * 1e3 : 0.0, o.conversion * 100,
                    o.conversion_paper * 100);
    };
    row("best", best);
    row("dish", dish);
    const double over_dish = best.apex_height_m / dish.apex_height_m - 1;
    std::printf("\nbest         %.1f %% %s the dish; found by %s in start %d\n",
                std::abs(over_dish) * 100, over_dish >= 0 ? "above" : "below",
                result.starts[result.best_start].found_by.c_str(), result.best_start);
    if (objective.goal == Goal::distance) {
        std::printf("distance     the best lands %.1f mm sideways at its apex (the dish %.1f mm)", 
                    best.horizontal_displacement_m * 1e3, dish.horizontal_displacement_m * 1e3);
        if (objective.min_height_m > 0) std::printf(", held to an apex of %.1f mm or more", objective.min_height_m * 1e3);
        std::printf("; take-off at %.1f deg from the vertical\n", best.takeoff_angle_deg);
    }
    if (objective.robust) {
        const RobustGoal& r = *objective.robust;
        const char* unit = objective.goal == Goal::height ? " mm" : "";
        const double scale = objective.goal == Goal::height ? 1e3 : 1;
        std::printf("robust       score %.1f%s: the %s of the %s over %zu draws of the fit (the rows above are "
                    "at the fitted values)\n",
                    result.best.score * scale, unit,
                    r.quantile ? (std::to_string(static_cast<int>(std::lround(r.q * 100))) + " % quantile").c_str() : "mean",
                    goal_name(objective.goal), r.draws.size());
    }
    std::printf("parameters  ");
    for (int i = 0; i < objective.dimension(); ++i)
        std::printf(" %s = %.5f", objective.variables[i].name.c_str(), result.best_x(i));
    std::printf("\nstarts      ");
    for (const StartResult& st : result.starts)
        std::printf(" [%d] %.5g (%s, %ld evals, %s)", st.start, st.best_score, st.found_by.c_str(),
                    st.evaluations, st.stop_reason.c_str());
    std::printf("\nevaluations  %ld (%ld new, %ld from the checkpoint); %ld invalid shapes "
                "scored by penalty, %ld unstable runs\n",
                result.evaluations, result.new_evaluations,
                result.evaluations - result.new_evaluations, result.invalid_evaluations,
                result.unstable_evaluations);
    std::printf("wall time    %.1f s\n", result.wall_time_s);
}

}  // namespace

int optimize(const OptimizeOptions& o) {
    const nlohmann::json document = document_with_overrides(o);
    ConstantsChoice choice = o.constants;
    if (document.is_object() && document.contains("ring"))
        choice.problem_ring = parse_ring(document.at("ring"), o.problem);
    // A robust problem's model is its fit's (the fitted constants and their ring, drawn from its
    // posterior): a ring given here would not reach the draws, so it is refused, not ignored.
    if (document.is_object() && document.contains("robust") && (!choice.ring.empty() || !choice.problem_ring.empty()))
        throw InputError(o.problem + ": a robust problem takes its ring with its constants from its fit "
                         "(robust.constants); give the ring to calibrate (--ring, or a JSON data file's \"ring\") "
                         "instead of here");
    OptimizeProblem problem = parse_optimize_problem(document, o.problem, choice.choose().physical, o.constants.file);
    SearchSettings& s = problem.search;
    s.threads = capped_threads(o.threads);
    if (o.time_limit_s) s.time_limit_s = *o.time_limit_s;
    if (o.target) s.target = *o.target;
    s.checkpoint_path = o.checkpoint;
    s.progress = !o.quiet && batch::is_root();
    s.interrupt_after = o.interrupt_after;
    validate(s);
    // Every output checked before the search: a path that cannot be written fails now, not
    // after the search's minutes. Rank 0 writes every output (the others read the checkpoint).
    const bool writes = batch::is_root();
    if (writes) {
        prepare_output_file(o.checkpoint, "--checkpoint");
        prepare_output_file(o.trace, "--trace");
        prepare_output_file(o.out, "--out");
    }
    if (!o.checkpoint.empty() && std::filesystem::exists(o.checkpoint) && !o.quiet && writes)
        std::cerr << "optimise: resuming from checkpoint '" << o.checkpoint << "'\n";

    received_signal = 0;
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    struct RestoreSignals {
        ~RestoreSignals() {
            std::signal(SIGINT, SIG_DFL);
            std::signal(SIGTERM, SIG_DFL);
        }
    } restore;
    const SearchResult result = search(problem.objective, s);
    if (!o.trace.empty() && writes) write_trace(o.trace, result);
    if (result.interrupted) {
        if (writes)
            std::cerr << "optimise: interrupted after " << result.evaluations << " evaluations; "
                  << (o.checkpoint.empty()
                          ? "nothing kept (give --checkpoint FILE to resume a search)"
                          : "run the same command again to resume from '" + o.checkpoint + "'")
                  << "\n";
        // 128 + the signal, as a shell reports a program the signal ended (130: Ctrl-C).
        return 128 + (received_signal ? static_cast<int>(received_signal) : SIGINT);
    }
    if (!result.best.valid) {
        const std::string what = "the search found no valid shape in " +
                                 std::to_string(result.evaluations) + " evaluations (" +
                                 std::to_string(result.unstable_evaluations) + " unstable)";
        if (result.unstable_evaluations == result.evaluations) throw UnstableError(what);
        throw InputError(o.problem + ": " + what + ": widen the variables' bounds or change the start");
    }
    const Scene dish_start = dish_scene(problem.objective);
    const Outcome dish = simulate(dish_start, problem.objective.run);
    if (dish.status != RunStatus::ok) throw UnstableError("the dish went unstable: " + dish.message);
    const Json file = optimum_shape_file(problem, result, dish);
    if (!o.out.empty() && writes) write_file_atomically(o.out, file.dump(2) + "\n");
    if (o.json) {
        Json j;
        j["problem"] = problem.name;
        j["objective"] = goal_name(problem.objective.goal);
        j["stored_energy_J"] = problem.objective.base.stored_energy_J;
        j["best_score"] = result.best.score;
        j["best_parameters"] = file["optimum"]["parameters"];
        j["shape"] = file["shape"];
        j["coordinates_m"] = coordinates_json(
            build_shape(problem.objective.model, problem.objective.spec_at(result.best_x)).position);
        j["dish_coordinates_m"] = coordinates_json(dish_start.initial_position);
        j["outcome"] = file["optimum"]["outcome"];
        j["dish"] = file["optimum"]["dish"];
        j["height_over_dish"] = file["optimum"]["height_over_dish"];
        j["found_by"] = file["optimum"]["found_by"];
        j["evaluations"] = result.evaluations;
        j["new_evaluations"] = result.new_evaluations;
        j["invalid_evaluations"] = result.invalid_evaluations;
        j["unstable_evaluations"] = result.unstable_evaluations;
        j["wall_time_s"] = result.wall_time_s;
        Json starts = Json::array();
        for (const StartResult& st : result.starts)
            starts.push_back({{"start", st.start},
                              {"best_score", st.best_score},
                              {"evaluations", st.evaluations},
                              {"found_by", st.found_by},
                              {"stop_reason", st.stop_reason}});
        j["starts"] = starts;
        if (writes) std::cout << j.dump(2) << "\n";
    } else if (writes) {
        print_summary(problem, result, dish);
    }
    return 0;
}

void setup_optimize(CLI::App& app) {
    auto o = std::make_shared<OptimizeOptions>();
    CLI::App* command = app.add_subcommand(
        "optimize", "search shapes at a fixed stored energy for the highest jump or the best "
        "energy conversion (the main job)");
    const auto ring = add_constants_file_and_ring(*command, o->constants.file);
    command->add_option("--problem", o->problem,
                        "problem file, or an embedded one: optimize-level1|2|3")
        ->capture_default_str();
    command->add_option("--objective", o->objective,
                        "height, conversion or distance (sideways, at the apex; overrides the problem)")
        ->check(CLI::IsMember({"height", "conversion", "distance"}));
    command->add_option("--min-height", o->min_height_m,
                        "distance: the apex a jump must reach [m] (the farthest jump at a height)");
    command->add_option("--algorithm", o->global,
                        "global stage: cmaes, crs2, direct-l, isres, esch or none");
    command->add_option("--local", o->local, "local polish: bobyqa, cobyla, sbplx, neldermead or none");
    command->add_option("--evals", o->evaluations, "evaluations per start, both stages");
    command->add_option("--starts", o->starts, "independent seeded starts");
    command->add_option("--seed", o->seed, "seed of the search")->check(seed_range());
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    command->add_option("--time-limit", o->time_limit_s, "stop after this wall time [s]");
    command->add_option("--target", o->target, "stop a start once its best reaches this score");
    command->add_option("--checkpoint", o->checkpoint,
                        "save progress here; an existing file is resumed from");
    command->add_option("--out", o->out, "write the best shape as a shape file (.json)");
    command->add_option("--trace", o->trace, "write every evaluation (CSV)");
    command->add_flag("--json", o->json, "print one JSON object instead of the summary");
    command->add_flag("--quiet", o->quiet, "no progress bar");
    command->add_option("--interrupt-after", o->interrupt_after,
                        "testing: stop as an interrupt would after N new evaluations")
        ->group("");
    examples(*command, {"optimize", "optimize --objective conversion --json",
                        "optimize --problem optimize-threads-level3 --out best.json "
                        "--checkpoint run.ckpt"});
    on_run(*command, [o, ring] {
        // The checkpoint is read and rewritten: an input to --out and --trace, an output to the rest.
        const std::vector<NamedPath> inputs{{"--problem", o->problem}, {"--ring", ring->ring},
                                            {"--constants", o->constants.file}};
        refuse_output_onto_inputs({"--checkpoint", o->checkpoint}, inputs);
        for (const NamedPath& output : {NamedPath{"--out", o->out}, NamedPath{"--trace", o->trace}}) {
            refuse_output_onto_inputs(output, inputs);
            refuse_output_onto_inputs(output, {{"--checkpoint", o->checkpoint}});
        }
        o->constants.ring = ring->description();
        return optimize(*o);
    });
}

}  // namespace ringjump::commands
