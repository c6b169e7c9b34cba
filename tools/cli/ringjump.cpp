// The ringjump command line: subcommands over the simulator library.
// Exit codes: 0 success, 2 bad input, 3 a run went unstable, 4 an output that cannot be written,
// 1 an internal error (a bug), 130/143 interrupted (optimize, SIGINT/SIGTERM).

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/step/explicit_integrator.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace {

using ringjump::InputError;
using Json = nlohmann::ordered_json;
using ringjump::outcome_json;
using ringjump::commands::add_outline_options;
using ringjump::commands::ConstantOptions;
using ringjump::commands::RingOptions;

constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitUnstable = 3;
constexpr int kExitOutput = 4;

// The error said once, by rank 0 (the other ranks' stderr is silenced). With several MPI ranks,
// an input or unstable error is met by every rank alike (each runs the same code on the same
// input, and a batch gives its items' errors to all), so each returns the code; an output error
// is rank 0's alone (it alone writes) and an internal one may be any rank's alone: those end
// every rank, or the others would wait for it in their next gather.
int report(int code, const std::string& what) {
    const bool alone = code == kExitOutput || code == kExitInternal;
    if (ringjump::batch::ranks() > 1 && alone) ringjump::batch::abort_all(code, what);
    std::cerr << "ringjump: error: " << what << "\n";
    return code;
}

struct SimulateOptions {
    ringjump::SceneRequest scene;
    std::optional<double> dt_s;  // default: kDefaultTimeStep_s, or half the explicit scheme's stable step
    std::string integrator = "implicit";
    double max_time_s = 2.0;
    std::string record_dir;
    int record_every = 10;
    bool json = false;
    bool full = false;
    bool no_self_contact = false;
    ConstantOptions constants;
    RingOptions ring;
};

void print_summary(const std::string& label, const ringjump::Outcome& r) {
    std::cout << std::setprecision(4) << "shape            " << label << " (" << r.particles
              << " particles, dt = " << r.dt_s << " s)\n"
              << "stored energy    " << r.stored_energy_J << " J above the circle\n"
              << "apex height      " << r.apex_height_m * 1e3 << " mm (centre of gravity; "
              << "start " << r.start_height_m * 1e3 << " mm)\n";
    if (!r.uniform_ring)
        std::cout << "ring             non-uniform (segments, payloads): " << r.ring_mass_kg * 1e3
                  << " g in all\n";
    if (r.took_off)
        std::cout << "take-off         " << r.takeoff_time_s * 1e3 << " ms\n";
    else
        std::cout << "take-off         never left the ground\n";
    std::cout << "conversion       " << r.conversion * 100 << " % (M g dh / dU); paper's "
              << "convention " << r.conversion_paper * 100 << " %\n"
              << "ground impulse   " << r.ground_impulse_Ns * 1e3 << " mN s\n";
    if (std::isfinite(r.min_self_clearance_m))
        std::cout << "self-clearance   " << r.min_self_clearance_m * 1e3 << " mm at the nearest ("
                  << (r.self_contact ? "the strip met itself" : "no self-contact") << ")\n";
    std::cout
              << "energy residual  " << std::setprecision(2) << r.energy_residual
              << " of dU unexplained (largest over the run " << r.max_energy_residual
              << "); the constraints' numerical work " << r.constraint_work_J * 1e6
              << " uJ\n"
              << "run              " << r.steps << " steps, " << std::setprecision(4)
              << r.simulated_time_s * 1e3 << " ms simulated in " << r.wall_time_s * 1e3
              << " ms (" << r.stop_reason << ")\n";
}

// A resampled outline's report, in the summary's layout.
void print_resample(const Json& r) {
    std::cout << std::setprecision(4) << "resampled        " << r["points_in"].get<int>() << " points ("
              << r["points_used"].get<int>() << " distinct, " << r["direction"].get<std::string>()
              << ") to " << r["particles"].get<int>() << " particles";
    if (r["smooth_m"].get<double>() > 0) std::cout << ", smoothed over " << r["smooth_m"].get<double>() * 1e3 << " mm";
    std::cout << "\n                 perimeter " << r["perimeter_m"].get<double>() * 1e3 << " mm scaled by "
              << std::setprecision(6) << r["scale"].get<double>() << std::setprecision(4)
              << "; particles at most " << r["max_distance_m"].get<double>() * 1e3
              << " mm from the outline; stored energy " << r["stored_energy_J"].get<double>() << " J\n";
}

// The options as typed, checked before anything is built (the library's checks name no option).
void check_scene_options(const ringjump::SceneRequest& scene) {
    if (scene.particles && (*scene.particles < 8 || *scene.particles > ringjump::kMaxParticles))
        throw InputError("--particles " + std::to_string(*scene.particles) + ": must be from 8 to " +
                         std::to_string(ringjump::kMaxParticles));
    if (scene.energy_J && !std::isfinite(*scene.energy_J))
        throw InputError("--energy: must be a finite number of joules");
}

int run_simulate(const SimulateOptions& o) {
    check_scene_options(o.scene);
    if (o.dt_s && !(*o.dt_s > 0 && std::isfinite(*o.dt_s))) {
        std::ostringstream out;
        out << "--dt " << *o.dt_s << ": dt = " << *o.dt_s << " s must be positive";
        throw InputError(out.str());
    }
    if (!(o.max_time_s > 0 && std::isfinite(o.max_time_s))) throw InputError("--max-time: must be positive");
    if (o.record_every < 1) throw InputError("--record-every " + std::to_string(o.record_every) + ": must be at least 1");
    ringjump::prepare_output_folder(o.record_dir, "--record");
    ringjump::commands::ConstantsChoice choice = o.constants.choice();
    choice.ring = o.ring.description();
    choice.problem_ring = ringjump::ring_of_shape(o.scene.shape);
    const ringjump::ChosenConstants constants = choice.choose();
    ringjump::SceneRequest request = o.scene;
    request.shape_widths = constants.shape_widths;
    const ringjump::Scene scene = ringjump::make_scene(request, constants.physical);
    ringjump::commands::say_resample_notes(scene);
    ringjump::RunOptions run;
    if (o.integrator == "explicit") run.integrator = ringjump::IntegratorKind::explicit_;
    if (o.dt_s) run.dt_s = *o.dt_s;
    else if (run.integrator == ringjump::IntegratorKind::explicit_)
        run.dt_s = 0.5 * ringjump::estimate_explicit_stable_step(scene.model);
    run.max_time_s = o.max_time_s;
    run.record_every = o.record_every;
    run.full = o.full;
    run.self_contact = !o.no_self_contact;
    ringjump::Recording recording;
    const bool record = !o.record_dir.empty();
    const ringjump::Outcome outcome =
        ringjump::simulate(scene, run, record ? &recording : nullptr);
    if (outcome.status != ringjump::RunStatus::ok) {
        std::cerr << "ringjump: unstable: " << outcome.message << "\n";
        return kExitUnstable;
    }
    auto outcome_document = [&] {
        auto document = outcome_json(outcome);
        if (scene.hold) document["hold"] = hold_json(*scene.hold);  // a thread-held shape
        if (scene.resample) document["resample"] = resample_json(*scene.resample);
        return document;
    };
    if (record) {
        ringjump::write_recording(o.record_dir, recording);
        ringjump::write_shape_csv(o.record_dir + "/initial_shape.csv", scene.initial_position);
        ringjump::write_file_atomically(o.record_dir + "/outcome.json", outcome_document().dump(2) + "\n");
    }
    if (o.json)
        std::cout << outcome_document().dump(2) << "\n";
    else {
        print_summary(o.scene.shape, outcome);
        if (scene.resample) print_resample(resample_json(*scene.resample));
    }
    return 0;
}

}  // namespace


int main(int argc, char** argv) {
    const ringjump::batch::Session mpi(argc, argv);  // MPI when started by mpirun or srun
    CLI::App app{"ringjump: simulate, optimise and calibrate the jump of an elastic ring", "ringjump"};
    app.require_subcommand(0, 1);
    app.set_version_flag("--version", ringjump::provenance());
    app.footer("Examples:\n"
               "  ringjump optimize                          the main job: the best shape at level 3\n"
               "  ringjump simulate --shape dish --level 3   one of the paper's shapes\n"
               "  ringjump reproduce                         the paper's Tables I and II\n"
               "Run 'ringjump COMMAND --help' for a command's options.");

    SimulateOptions sim;
    CLI::App* simulate = app.add_subcommand("simulate", "simulate one jump and report its outcome");
    simulate->add_option("--shape", sim.scene.shape,
                         "oval, cap, cup, peanut, dish, a shape problem (.json) or particle "
                         "coordinates (.csv, header x,y)")
        ->capture_default_str();
    simulate->add_option("--energy", sim.scene.energy_J, "stored energy above the circle [J]");
    simulate->add_option("--level", sim.scene.level,
                         "the paper's energy level 1, 2 or 3 (default 3: 11.63e-2 J)");
    simulate->add_option("--particles", sim.scene.particles, "particle count N (default 64)");
    add_outline_options(*simulate, sim.scene);
    simulate->add_option("--dt", sim.dt_s,
                         "time step [s] (default 1.5e-5, less for a nearly undamped ring; explicit: "
                         "half its stable step)");
    simulate->add_option("--integrator", sim.integrator,
                         "implicit (default: RATTLE, implicit dampers and contact) or explicit "
                         "(the paper-style baseline)")
        ->check(CLI::IsMember({"implicit", "explicit"}))
        ->capture_default_str();
    simulate->add_option("--max-time", sim.max_time_s, "longest simulated time [s]")
        ->capture_default_str();
    simulate->add_option("--record", sim.record_dir,
                         "write series.csv, frames.csv, outcome.json into this folder");
    simulate->add_option("--record-every", sim.record_every, "steps between recorded rows")
        ->capture_default_str();
    simulate->add_flag("--json", sim.json, "print one JSON object instead of the summary");
    simulate->add_flag("--full", sim.full,
                       "no shortcuts: simulate the flight step by step to the apex");
    simulate->add_flag("--no-self-contact", sim.no_self_contact,
                       "no self-contact forces: the strip may pass through itself (its clearance "
                       "is still reported)");
    sim.constants.add_to(*simulate);
    sim.ring.add_to(*simulate);

    ringjump::commands::ReproduceOptions reproduce;
    CLI::App* reproduce_cmd = app.add_subcommand(
        "reproduce", "the paper's 12 scenes beside its Tables I and II (OpenMP across scenes)");
    reproduce_cmd->add_flag("--json", reproduce.json, "print one JSON object with a row per scene");
    reproduce_cmd->add_option("--constants", reproduce.constants.file,
                     "a constants file (calibrate --save, or by hand)");
    reproduce_cmd->add_option("--results", reproduce.results_dir,
                              "folder for reproduction.md/.csv ('' to write nothing)")
        ->capture_default_str();
    reproduce_cmd->add_option("--threads", reproduce.threads, "OpenMP threads (0: all cores)");
    reproduce_cmd->add_option("--dt", reproduce.dt_s, "time step [s]")->capture_default_str();
    reproduce_cmd->add_option("--bands", reproduce.bands,
                              "a fit's constants file: each scene's 90 % band over its posterior");
    reproduce_cmd->add_option("--samples", reproduce.samples, "posterior draws for --bands")
        ->capture_default_str();
    reproduce_cmd->add_option("--seed", reproduce.seed, "seed of the draws")->capture_default_str();

    ringjump::commands::FitPresetsOptions fit;
    CLI::App* fit_cmd = app.add_subcommand(
        "fit-presets", "apply the stated rule that fixes each preset's one free parameter, "
                       "rewriting problems/*.json");
    fit_cmd->add_option("--problems", fit.problems_dir, "the problems folder")->capture_default_str();
    fit_cmd->add_option("--threads", fit.threads, "OpenMP threads (0: all cores)");

    ringjump::commands::BenchOptions bench;
    RingOptions bench_ring;
    CLI::App* bench_cmd = app.add_subcommand(
        "bench", "run time against error over the paper's scenes (or --stress: the stability suite)");
    bench_cmd->add_option("--constants", bench.constants.file,
                     "a constants file (calibrate --save, or by hand)");
    bench_ring.add_to(*bench_cmd);
    bench_cmd->add_option("--scenes", bench.scenes, "SHAPE:LEVEL,... (default: the 12 paper scenes)");
    bench_cmd->add_option("--results", bench.results_dir, "output folder")->capture_default_str();
    bench_cmd->add_flag("--quick", bench.quick, "a few settings only (a smoke test)");
    bench_cmd->add_flag("--stress", bench.stress, "the stability stress suite");
    bench_cmd->add_flag("--self-contact-cost", bench.self_contact_cost,
                        "time the scenes with and without self-contact (prints; writes nothing)");
    bench_cmd->add_option("--runs", bench.stress_runs, "random cases of the stress suite")
        ->capture_default_str();
    bench_cmd->add_option("--seed", bench.seed, "seed of the stress suite")->capture_default_str();
    bench_cmd->add_option("--baseline", bench.baseline,
                          "a ringjump program of an earlier commit, timed on the same scenes");

    ringjump::commands::OptimizeOptions opt;
    RingOptions opt_ring;
    CLI::App* optimize_cmd = app.add_subcommand(
        "optimize", "search shapes at a fixed stored energy for the highest jump or the best "
                    "energy conversion (the main job)");
    optimize_cmd->add_option("--constants", opt.constants.file,
                     "a constants file (calibrate --save, or by hand)");
    opt_ring.add_to(*optimize_cmd);
    optimize_cmd->add_option("--problem", opt.problem,
                             "problem file, or an embedded one: optimize-level1|2|3")
        ->capture_default_str();
    optimize_cmd->add_option("--objective", opt.objective,
                             "height, conversion or distance (sideways, at the apex; overrides the problem)")
        ->check(CLI::IsMember({"height", "conversion", "distance"}));
    optimize_cmd->add_option("--min-height", opt.min_height_m,
                             "distance: the apex a jump must reach [m] (the farthest jump at a height)");
    optimize_cmd->add_option("--algorithm", opt.global,
                             "global stage: cmaes, crs2, direct-l, isres, esch or none");
    optimize_cmd->add_option("--local", opt.local, "local polish: bobyqa, cobyla, sbplx, neldermead or none");
    optimize_cmd->add_option("--evals", opt.evaluations, "evaluations per start, both stages");
    optimize_cmd->add_option("--starts", opt.starts, "independent seeded starts");
    optimize_cmd->add_option("--seed", opt.seed, "seed of the search");
    optimize_cmd->add_option("--threads", opt.threads, "OpenMP threads (0: all cores)");
    optimize_cmd->add_option("--time-limit", opt.time_limit_s, "stop after this wall time [s]");
    optimize_cmd->add_option("--target", opt.target, "stop a start once its best reaches this score");
    optimize_cmd->add_option("--checkpoint", opt.checkpoint,
                             "save progress here; an existing file is resumed from");
    optimize_cmd->add_option("--out", opt.out, "write the best shape as a shape file (.json)");
    optimize_cmd->add_option("--trace", opt.trace, "write every evaluation (CSV)");
    optimize_cmd->add_flag("--json", opt.json, "print one JSON object instead of the summary");
    optimize_cmd->add_flag("--quiet", opt.quiet, "no progress bar");
    optimize_cmd->add_option("--interrupt-after", opt.interrupt_after,
                             "testing: stop as an interrupt would after N new evaluations")
        ->group("");

    ringjump::commands::CalibrateOptions cal;
    RingOptions cal_ring;
    CLI::App* calibrate_cmd = app.add_subcommand(
        "calibrate", "fit the model's constants (and the presets' dent widths) to measured heights");
    calibrate_cmd->add_option("--data", cal.data,
                              "CSV: shape, level or stored_energy_J, height_mm, [sigma_mm]; or JSON: "
                              "{\"ring\": {...}, \"measurements\": [{\"shape\": ..., \"level\": ..., "
                              "\"height_mm\": ...}]} (default: the paper's Table I)");
    cal_ring.add_to(*calibrate_cmd);
    calibrate_cmd->add_option("--params", cal.parameters,
                              "comma-separated: k_bend, b_bend, k_ground, b_ground, mu_static, "
                              "mu_kinetic, SHAPE.width (default b_bend and the four presets' .width)");
    calibrate_cmd->add_option("--prior", cal.priors,
                              "NAME=WIDTH,...: a Gaussian prior on ln NAME about its start (the paper's) "
                              "value, WIDTH the std dev of ln NAME (1: a factor e); NAME must be fitted");
    calibrate_cmd->add_option("--loss", cal.loss, "none, huber, cauchy or soft_l1 (scale one sigma)")
        ->check(CLI::IsMember({"none", "huber", "cauchy", "soft_l1"}))
        ->capture_default_str();
    calibrate_cmd->add_option("--relative-step", cal.relative_step,
                              "central-difference step, relative")->capture_default_str();
    calibrate_cmd->add_option("--max-iterations", cal.max_iterations, "Ceres iterations")
        ->capture_default_str();
    calibrate_cmd->add_option("--particles", cal.particles, "particle count")->capture_default_str();
    calibrate_cmd->add_option("--dt", cal.dt_s,
                              "time step [s] (default: each model's own, 1.5e-5 at the paper's constants, less for a nearly undamped or a heavily damped ring)");
    calibrate_cmd->add_option("--threads", cal.threads, "OpenMP threads (0: all cores)");
    calibrate_cmd->add_flag("--no-cv", cal.no_cv, "skip the cross-validation refits");
    calibrate_cmd->add_flag("--json", cal.json, "print one JSON object instead of the summary");
    calibrate_cmd->add_flag("--quiet", cal.quiet, "no progress lines");
    calibrate_cmd->add_option("--save", cal.save,
                              "write the fit as a constants file (FIT.json) for --constants elsewhere");
    calibrate_cmd->add_option("--results", cal.results_dir,
                              "write calibration.md and calibration.json here (with a step scan)");

    ringjump::commands::RenderOptions ren;
    RingOptions ren_ring;
    CLI::App* render_cmd = app.add_subcommand(
        "render", "simulate one jump and draw it: strip, animation, force, energies, shape");
    render_cmd->add_option("--constants", ren.constants.file,
                     "a constants file (calibrate --save, or by hand)");
    ren_ring.add_to(*render_cmd);
    render_cmd->add_option("--shape", ren.scene.shape,
                           "oval, cap, cup, peanut, dish, a shape problem (.json) or coordinates (.csv)")
        ->capture_default_str();
    render_cmd->add_option("--energy", ren.scene.energy_J, "stored energy above the circle [J]");
    render_cmd->add_option("--level", ren.scene.level, "the paper's energy level 1, 2 or 3");
    render_cmd->add_option("--particles", ren.scene.particles, "particle count N");
    add_outline_options(*render_cmd, ren.scene);
    render_cmd->add_option("--out", ren.out_dir, "folder for the figures and the recording")
        ->capture_default_str();
    render_cmd->add_option("--title", ren.title, "title of the figures (default: the shape)");
    render_cmd->add_option("--dt", ren.dt_s, "time step [s]")->capture_default_str();
    render_cmd->add_option("--record-every", ren.record_every, "steps between recorded frames")
        ->capture_default_str();
    render_cmd->add_flag("--no-self-contact", ren.no_self_contact,
                         "no self-contact forces: the strip may pass through itself");
    render_cmd->add_flag("--quiet", ren.quiet, "no summary line");

    ringjump::commands::FitThreadsOptions fth;
    CLI::App* fit_threads_cmd = app.add_subcommand(
        "fit-threads", "the thread layout whose held shape comes nearest a shape, both jumped");
    fit_threads_cmd->add_option("--shape", fth.scene.shape, "a preset or a shape file")->required();
    fit_threads_cmd->add_option("--energy", fth.scene.energy_J, "stored energy above the circle [J]");
    fit_threads_cmd->add_option("--level", fth.scene.level, "the paper's energy level 1, 2 or 3");
    fit_threads_cmd->add_option("--particles", fth.scene.particles, "particle count N");
    add_outline_options(*fit_threads_cmd, fth.scene);
    fit_threads_cmd->add_option("--count", fth.count, "threads, 2 to 6")
        ->check(CLI::Range(2, 6))->capture_default_str();
    fit_threads_cmd->add_option("--start", fth.start,
                                "a start layout u:ratio,u:ratio,... (may be repeated; tried first)");
    fit_threads_cmd->add_option("--starts", fth.starts,
                                "starts in all: the given, then symmetric layouts, then random ones")
        ->check(CLI::Range(1, 1000))->capture_default_str();
    fit_threads_cmd->add_option("--seed", fth.seed, "seed of the random starts")->capture_default_str();
    fit_threads_cmd->add_option("--threads", fth.threads, "threads over the starts (0: all cores)")
        ->capture_default_str();
    fit_threads_cmd->add_option("--iterations", fth.iterations, "Ceres iterations per start")
        ->capture_default_str();
    fit_threads_cmd->add_option("--dt", fth.dt_s, "time step of the two jumps [s]")->capture_default_str();
    fit_threads_cmd->add_flag("--full", fth.full, "the flight step by step");
    fit_threads_cmd->add_option("--out", fth.out, "write the layout as a shape file (.json)");
    fit_threads_cmd->add_flag("--json", fth.json, "print one JSON object");
    ConstantOptions fth_constants;
    RingOptions fth_ring;
    fth_constants.add_to(*fit_threads_cmd);
    fth_ring.add_to(*fit_threads_cmd);

    ringjump::commands::SensitivityOptions sens;
    RingOptions sens_ring;
    CLI::App* sensitivity_cmd = app.add_subcommand(
        "sensitivity", "a sensitivity study of the apex height: sweeps, elasticities, Morris, Sobol");
    sensitivity_cmd->add_option("--constants", sens.constants.file,
                     "a constants file (calibrate --save, or by hand)");
    sens_ring.add_to(*sensitivity_cmd);
    sensitivity_cmd->add_option("--study", sens.study, "study file, or an embedded problems/study-*.json name")
        ->required();
    sensitivity_cmd->add_option("--shard", sens.shard, "I/N: run part I of N and write it (join with merge)");
    sensitivity_cmd->add_option("--export-design", sens.export_design,
                                "write the study's design to FILE (SALib's row order, numpy.savetxt's text) "
                                "and run nothing");
    sensitivity_cmd->add_option("--results", sens.results_dir, "output folder")->capture_default_str();
    sensitivity_cmd->add_option("--threads", sens.threads, "OpenMP threads (0: all cores)");
    sensitivity_cmd->add_flag("--json", sens.json, "print the analysis as JSON");
    sensitivity_cmd->add_flag("--quiet", sens.quiet, "no progress bar");

    ringjump::commands::PredictOptions pre;
    CLI::App* predict_cmd = app.add_subcommand(
        "predict", "a shape's apex over a fit's posterior: mean, spread and quantiles");
    predict_cmd->add_option("--shape", pre.scene.shape, "oval, cap, cup, peanut, dish or a shape file")
        ->capture_default_str();
    predict_cmd->add_option("--energy", pre.scene.energy_J, "stored energy above the circle [J]");
    predict_cmd->add_option("--level", pre.scene.level, "the paper's energy level 1, 2 or 3");
    predict_cmd->add_option("--particles", pre.scene.particles, "particle count N");
    add_outline_options(*predict_cmd, pre.scene);
    predict_cmd->add_option("--constants", pre.constants, "the fit's constants file (calibrate --save)")
        ->required();
    predict_cmd->add_option("--samples", pre.samples, "posterior samples")->capture_default_str();
    predict_cmd->add_option("--seed", pre.seed, "seed of the samples")->capture_default_str();
    predict_cmd->add_option("--quantile", pre.quantile, "also report this quantile (0 to 1)");
    predict_cmd->add_option("--dt", pre.dt_s,
                            "time step [s] (default: each draw's own, 1.5e-5 at the paper's constants, less for a nearly undamped or a heavily damped ring)");
    predict_cmd->add_option("--threads", pre.threads, "OpenMP threads (0: all cores)");
    predict_cmd->add_flag("--json", pre.json, "print the prediction as JSON");

    ringjump::commands::MergeOptions mrg;
    CLI::App* merge_cmd = app.add_subcommand("merge", "join the shards of a sensitivity study and analyse it");
    merge_cmd->add_option("files", mrg.files, "the shard files (.csv)")->required();
    merge_cmd->add_option("--results", mrg.results_dir, "output folder")->capture_default_str();
    merge_cmd->add_flag("--json", mrg.json, "print the analysis as JSON");

    // Two or three examples at the end of each command's --help.
    auto examples = [](CLI::App* command, std::initializer_list<const char*> lines) {
        std::string text = "Examples:";
        for (const char* line : lines) text.append("\n  ringjump ").append(line);
        command->footer(text);
    };
    examples(simulate, {"simulate --shape dish --level 3",
                        "simulate --shape my-profile.json --energy 0.05 --json",
                        "simulate --shape my-traced-ring.csv --record out/",
                        "simulate --shape traced-outline.csv --resample --units mm --smooth 5e-4"});
    examples(reproduce_cmd, {"reproduce", "reproduce --json --results ''",
                             "reproduce --constants fit.json --bands fit.json"});
    examples(fit_cmd, {"fit-presets --problems problems", "fit-presets --problems my-problems --threads 2"});
    examples(bench_cmd, {"bench --quick", "bench --scenes dish:3,cap:1 --results bench-out",
                         "bench --stress --runs 30"});
    examples(optimize_cmd, {"optimize", "optimize --objective conversion --json",
                            "optimize --problem optimize-threads-level3 --out best.json "
                            "--checkpoint run.ckpt"});
    examples(calibrate_cmd, {"calibrate --save fit.json", "calibrate --data my-heights.csv --params b_bend,k_ground",
                             "calibrate --params b_bend,b_ground --prior b_ground=1",
                             "calibrate --results results --quiet"});
    examples(render_cmd, {"render --shape dish --level 3 --out dish-render",
                          "render --shape results/optimal-level3.json --out best"});
    examples(fit_threads_cmd, {"fit-threads --shape dish --level 3 --count 4",
                               "fit-threads --shape results/optimal-level3.json --out held.json"});
    examples(sensitivity_cmd, {"sensitivity --study study-dish-sweep",
                               "sensitivity --study study-dish-sobol --shard 1/4 --results shards",
                               "sensitivity --study study-dish-sobol --export-design dish-sobol.txt"});
    examples(predict_cmd, {"predict --shape dish --level 3 --constants fit.json",
                           "predict --shape best.json --constants fit.json --samples 1000 --quantile 0.1 --json"});
    examples(merge_cmd, {"merge shards/study-dish-sobol.shard-*-of-4.csv --results study"});

    if (argc == 1) {  // nothing asked: say what can be asked
        std::cout << app.help();
        return 0;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --help-all, --version
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // CLI11's own words, said to be about the command line, with where to look.
        std::cerr << "ringjump: error: command line: " << e.what() << "\n"
                  << "Run 'ringjump --help' or 'ringjump SUBCOMMAND --help' for the options.\n";
        return kExitBadInput;
    }

    try {
        // The commands whose batches spread over MPI ranks; any other would only run N times.
        if (ringjump::batch::ranks() > 1 && !*optimize_cmd && !*calibrate_cmd && !*predict_cmd &&
            !*sensitivity_cmd)
            throw InputError((app.get_subcommands().empty() ? std::string("ringjump")
                                                            : app.get_subcommands().front()->get_name()) +
                             ": runs on one process; only optimize, calibrate, predict and "
                             "sensitivity spread over MPI ranks (run it without mpirun or srun)");
        if (*simulate) return run_simulate(sim);
        if (*reproduce_cmd) return ringjump::commands::reproduce(reproduce);
        if (*fit_cmd) return ringjump::commands::fit_presets(fit);
        bench.constants.ring = bench_ring.description();
        opt.constants.ring = opt_ring.description();
        cal.ring = cal_ring.description();
        ren.constants.ring = ren_ring.description();
        sens.constants.ring = sens_ring.description();
        if (*bench_cmd) return ringjump::commands::bench(bench);
        if (*optimize_cmd) return ringjump::commands::optimize(opt);
        if (*calibrate_cmd) return ringjump::commands::calibrate(cal);
        if (*render_cmd) return ringjump::commands::render(ren);
        if (*fit_threads_cmd) {
            // The ring the held shape is for: the flags', over the shape file's own (as simulate).
            fth.constants = fth_constants.choice();
            fth.constants.ring = fth_ring.description();
            fth.constants.problem_ring = ringjump::ring_of_shape(fth.scene.shape);
            return ringjump::commands::fit_threads(fth);
        }
        if (*sensitivity_cmd) return ringjump::commands::sensitivity(sens);
        if (*merge_cmd) return ringjump::commands::merge(mrg);
        if (*predict_cmd) return ringjump::commands::predict(pre);
        std::cout << app.help();  // options of no command (none are): the help
        return 0;
    } catch (const InputError& e) {
        return report(kExitBadInput, e.what());
    } catch (const ringjump::UnstableError& e) {
        return report(kExitUnstable, std::string("unstable: ") + e.what());
    } catch (const ringjump::IoError& e) {
        return report(kExitOutput, e.what());
    } catch (const std::filesystem::filesystem_error& e) {
        return report(kExitOutput, std::string("file system: ") + e.what());
    } catch (const nlohmann::json::exception& e) {
        // A reader let a JSON library error through: still the input's fault, said as such.
        return report(kExitBadInput, std::string("JSON input: ") + e.what());
    } catch (const std::bad_alloc&) {
        return report(kExitBadInput, "out of memory: the request is larger than this machine "
                                     "can hold (see the limits in the README)");
    } catch (const std::exception& e) {
        return report(kExitInternal, std::string("internal error (please report it): ") + e.what());
    }
}
