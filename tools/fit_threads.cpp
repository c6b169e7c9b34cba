// `ringjump fit-threads`: the thread layout whose held shape comes nearest a given shape (a
// preset, a shape file), both jumped at the same energy and step, and the layout as a shape file.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include <ringjump/errors.hpp>
#include <ringjump/output.hpp>
#include <ringjump/problem.hpp>
#include <ringjump/scene.hpp>
#include <ringjump/shapes.hpp>
#include <ringjump/threads.hpp>

#include "commands.hpp"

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
    const Scene target = make_scene(o.scene, PhysicalConstants{});
    const Model& model = target.model;
    const double energy = bending_energy(model, target.initial_position);
    std::vector<std::vector<ThreadTie>> starts =
        o.start.empty() ? default_starts(o.count) : std::vector<std::vector<ThreadTie>>{parse_start(o.start)};
    ThreadFit best;
    best.rms_m = std::numeric_limits<double>::infinity();
    std::string last_error;
    for (const auto& start : starts) {
        try {
            ThreadFit fit = fit_threads(model, target.initial_position, energy, start, o.iterations);
            ShapeSpec spec;
            spec.profile.basis = CurvatureProfile::Basis::threads;
            spec.profile.threads = fit.ties;
            spec.stored_energy_J = energy;
            if (!build_shape(model, spec).validity.valid()) continue;  // e.g. a slack thread
            if (fit.rms_m < best.rms_m) best = std::move(fit);
        } catch (const InputError& e) {
            last_error = e.what();
        }
    }
    if (!std::isfinite(best.rms_m))
        throw InputError("fit-threads: no start gave a thread layout that can be held" +
                         (last_error.empty() ? std::string() : " (" + last_error + ")"));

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
        write_file_atomically(o.out, file.dump(2) + "\n");
    }
    if (o.json) {
        std::cout << result.dump(2) << "\n";
    } else {
        std::cout << "fit-threads: " << o.scene.shape << " at " << energy << " J with "
                  << best.ties.size() << " threads: RMS distance " << best.rms_m * 1e3
                  << " mm; jumps " << thread_outcome.apex_height_m * 1e3 << " mm (the shape "
                  << shape_outcome.apex_height_m * 1e3 << " mm)\n";
        for (const HeldThread& t : best.hold.threads)
            std::cout << "  thread at u = " << t.at << " (particle " << t.attachment.particle
                      << "): " << t.length_m * 1e3 << " mm, " << t.tension_N << " N\n";
    }
    return 0;
}

}  // namespace ringjump::commands
