// `ringjump fit-threads`: the thread layout whose held shape comes nearest a given shape (a
// preset, a shape file), both jumped at the same energy and step, and the layout as a shape file.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/shapes/threads.hpp>

#include "commands.hpp"
#include "options.hpp"
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/optim/search/thread_fit.hpp>

namespace ringjump::commands {

namespace {

using Json = nlohmann::ordered_json;

// Starting layouts for K threads (all ratios 1): dents pulled at the top, the bottom or both.
std::vector<std::vector<ThreadTie>> default_starts(int count) {
    auto of = [](std::initializer_list<double> at) {
        std::vector<ThreadTie> ties;
        for (double u : at) ties.push_back({u, 1.0});
        return ties;
    };
    switch (count) {
        case 2: return {of({0.0, 0.5}), of({0.25, 0.75})};
        case 3: return {of({0.5, 0.1, 0.9}), of({0.0, 0.4, 0.6}), of({0.5, 0.2, 0.8})};
        case 4: return {of({0.45, 0.55, 0.1, 0.9}), of({0.5, 0.1, 0.9, 0.0}), of({0.0, 0.4, 0.6, 0.5})};
        case 5: return {of({0.4, 0.5, 0.6, 0.1, 0.9}), of({0.5, 0.0, 0.1, 0.9, 0.3})};
        default: return {of({0.4, 0.5, 0.6, 0.1, 0.0, 0.9})};
    }
}

std::vector<ThreadTie> parse_start(const std::string& text) {
    std::vector<ThreadTie> ties;
    std::stringstream list(text);
    std::string item;
    while (std::getline(list, item, ',')) {
        const auto colon = item.find(':');
        try {
            ThreadTie t;
            t.at = std::stod(item.substr(0, colon));
            t.length_ratio = colon == std::string::npos ? 1.0 : std::stod(item.substr(colon + 1));
            ties.push_back(t);
        } catch (const std::exception&) {
            throw InputError("--start: '" + item + "' is not u or u:ratio");
        }
    }
    return ties;
}

Json ties_json(const std::vector<ThreadTie>& ties) {
    Json list = Json::array();
    for (const ThreadTie& t : ties) list.push_back({{"at", t.at}, {"length_ratio", t.length_ratio}});
    return list;
}

}  // namespace

int fit_threads(const FitThreadsOptions& o) {
    prepare_output_file(o.out, "--out");  // checked before the fit, not after it
    if (o.threads < 0) throw InputError("--threads must not be negative, is " + std::to_string(o.threads));
    if (o.iterations < 0) throw InputError("--iterations must not be negative, is " + std::to_string(o.iterations));
    const ChosenConstants chosen = o.constants.choose();
    SceneRequest request = o.scene;
    request.shape_widths = chosen.shape_widths;
    const Scene target = make_scene(request, chosen.physical);
    const Model& model = target.model;
    const double energy = bending_energy(model, target.initial_position);
    std::vector<std::vector<ThreadTie>> given;
    for (const std::string& text : o.start) {
        given.push_back(parse_start(text));
        if (const std::string problem = validate_threads(given.back()); !problem.empty())
            throw InputError("--start '" + text + "': " + problem);
        if (static_cast<int>(given.back().size()) != o.count)
            throw InputError("--start '" + text + "' has " + std::to_string(given.back().size()) +
                             " threads, --count is " + std::to_string(o.count));
    }
    if (given.empty()) given = default_starts(o.count);
    const std::vector<std::vector<ThreadTie>> starts =
        thread_fit_starts(o.count, std::max(o.starts, static_cast<int>(o.start.size())), o.seed, given);
    // A fit counts only when its layout builds a valid shape (no slack thread, no overlap,
    // within the strain), as a shape file of it would.
    auto buildable = [&](const ThreadFit& fit) {
        ShapeSpec spec;
        spec.profile.basis = CurvatureProfile::Basis::threads;
        spec.profile.threads = fit.ties;
        spec.stored_energy_J = energy;
        const ShapeValidity v = build_shape(model, spec).validity;
        return v.valid() ? std::string() : "its layout builds no valid shape: " + v.problems();
    };
    const ThreadMultiFit fits = fit_threads_from_starts(model, target.initial_position, energy, starts,
                                                        o.iterations, o.threads, buildable);
    if (fits.best < 0) {
        std::string why;
        for (std::size_t i = 0; i < fits.starts.size(); ++i)
            why += "\n  start " + std::to_string(i) + ": " + fits.starts[i].error;
        throw InputError("fit-threads: no start gave a thread layout that can be held" + why);
    }
    const ThreadFit& best = fits.starts[fits.best].fit;

    RunOptions run;
    run.dt_s = o.dt_s;
    run.full = o.full;
    const Outcome shape_outcome = simulate(target, run);
    const Outcome thread_outcome = simulate({model, best.hold.position}, run);
    if (shape_outcome.status != RunStatus::ok || thread_outcome.status != RunStatus::ok) {
        std::cerr << "ringjump: unstable: " << shape_outcome.message << thread_outcome.message << "\n";
        return 3;
    }
    Json result;
    result["shape"] = o.scene.shape;
    result["stored_energy_J"] = energy;
    result["particles"] = model.particles;
    result["threads"] = ties_json(best.ties);
    result["rms_distance_m"] = best.rms_m;
    result["evaluations"] = best.evaluations;
    result["iterations"] = best.iterations;
    result["termination"] = best.termination;
    result["seed"] = o.seed;
    result["best_start"] = fits.best;
    Json tried = Json::array();
    for (const ThreadFitStart& s : fits.starts) {
        Json one;
        one["start"] = ties_json(s.start);
        one["ok"] = s.ok;
        if (!s.error.empty()) one["error"] = s.error;
        if (s.fit.hold.position.size() > 0) {
            one["threads"] = ties_json(s.fit.ties);
            one["rms_distance_m"] = s.fit.rms_m;
            one["iterations"] = s.fit.iterations;
            one["evaluations"] = s.fit.evaluations;
            one["failed_evaluations"] = s.fit.failed_evaluations;
            one["termination"] = s.fit.termination;
        }
        tried.push_back(one);
    }
    result["starts"] = tried;
    result["hold"] = hold_json(best.hold);
    result["shape_apex_m"] = shape_outcome.apex_height_m;
    result["threads_apex_m"] = thread_outcome.apex_height_m;
    result["dt_s"] = thread_outcome.dt_s;

    if (!o.out.empty()) {
        Json file;
        file["description"] = "thread layout nearest '" + o.scene.shape + "' (ringjump fit-threads)";
        file["particles"] = model.particles;
        file["stored_energy_J"] = energy;
        file["shape"] = {{"basis", "threads"}, {"threads", ties_json(best.ties)}};
        file["fit"] = {{"target", o.scene.shape}, {"rms_distance_m", best.rms_m}};
        // The layout holds this shape on this ring: a shape file on another carries its ring.
        if (!is_paper_ring(model.constants)) file["ring"] = ring_section(model.constants);
        write_file_atomically(o.out, file.dump(2) + "\n");
    }
    if (o.json) {
        std::cout << result.dump(2) << "\n";
    } else {
        std::cout << "fit-threads: " << o.scene.shape << " at " << energy << " J with "
                  << best.ties.size() << " threads: RMS distance " << best.rms_m * 1e3
                  << " mm; jumps " << thread_outcome.apex_height_m * 1e3 << " mm (the shape "
                  << shape_outcome.apex_height_m * 1e3 << " mm); best of " << fits.starts.size()
                  << " starts (start " << fits.best << ", " << best.iterations << " iterations)\n";
        for (const HeldThread& t : best.hold.threads)
            std::cout << "  thread at u = " << t.at << " (particle " << t.attachment.particle
                      << "): " << t.length_m * 1e3 << " mm, " << t.tension_N << " N\n";
    }
    return 0;
}

void setup_fit_threads(CLI::App& app) {
    auto o = std::make_shared<FitThreadsOptions>();
    auto model = std::make_shared<ModelOptions>();
    CLI::App* command = app.add_subcommand(
        "fit-threads", "the thread layout whose held shape comes nearest a shape, both jumped");
    command->add_option("--shape", o->scene.shape, "a preset or a shape file")->required();
    add_scene_options(*command, o->scene);
    command->add_option("--count", o->count, "threads, 2 to 6")
        ->check(CLI::Range(2, 6))->capture_default_str();
    command->add_option("--start", o->start,
                        "a start layout u:ratio,u:ratio,... (may be repeated; tried first)");
    command->add_option("--starts", o->starts,
                        "starts in all: the given, then symmetric layouts, then random ones")
        ->check(CLI::Range(1, 1000))->capture_default_str();
    command->add_option("--seed", o->seed, "seed of the random starts")->check(seed_range())->capture_default_str();
    command->add_option("--threads", o->threads, "threads over the starts (0: all cores)")
        ->capture_default_str();
    command->add_option("--iterations", o->iterations, "Ceres iterations per start")
        ->capture_default_str();
    command->add_option("--dt", o->dt_s, "time step of the two jumps [s] (default: the model's own, as simulate)");
    command->add_flag("--full", o->full, "the flight step by step");
    command->add_option("--out", o->out, "write the layout as a shape file (.json)");
    command->add_flag("--json", o->json, "print one JSON object");
    model->add_to(*command);
    examples(*command, {"fit-threads --shape dish --level 3 --count 4",
                        "fit-threads --shape results/optimal-level3.json --out held.json"});
    on_run(*command, [o, model] {
        refuse_output_onto_inputs({"--out", o->out}, {{"--shape", o->scene.shape}, {"--ring", model->ring.ring},
                                                      {"--constants", model->constants.file}});
        // The ring the held shape is for: the flags', over the shape file's own (as simulate).
        o->constants = model->choice(o->scene.shape);
        return fit_threads(*o);
    });
}

}  // namespace ringjump::commands
