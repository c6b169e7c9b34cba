// `ringjump bench`: run time against error (the work-precision study), and `--stress`, the
// stability stress suite. Timings are taken one run at a time on one core.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/step/explicit_integrator.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/scenes/stress.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

struct SceneId {
    std::string shape;
    int level;
    [[nodiscard]] std::string label() const { return shape + ":" + std::to_string(level); }
};

std::vector<SceneId> parse_scenes(const std::string& text) {
    std::vector<SceneId> scenes;
    if (text.empty()) {
        for (const std::string& s : paper_shapes())
            for (int level = 1; level <= 3; ++level) scenes.push_back({s, level});
        return scenes;
    }
    std::istringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        const auto colon = item.find(':');
        const std::string level = colon == std::string::npos ? "" : item.substr(colon + 1);
        if (colon == std::string::npos || !is_preset(item.substr(0, colon)) ||
            (level != "1" && level != "2" && level != "3"))
            throw InputError("--scenes: '" + item + "' is not SHAPE:LEVEL (cap, cup, peanut, dish; 1-3)");
        scenes.push_back({item.substr(0, colon), level[0] - '0'});
        level_energy(scenes.back().level);  // validates the level
    }
    return scenes;
}

// The constants the study's scenes run on (--constants), read once.
using SceneConstants = ChosenConstants;

Scene make(const SceneId& id, int particles, const SceneConstants& constants) {
    SceneRequest request;
    request.shape = id.shape;
    request.level = id.level;
    request.particles = particles;
    request.shape_widths = constants.shape_widths;
    return make_scene(request, constants.physical);
}

struct Timed {
    Outcome outcome;
    double seconds = 0;  // the fastest of the repeats
};

Timed timed_run(const Scene& scene, const RunOptions& options, int repeats) {
    Timed t;
    t.seconds = 1e300;
    for (int r = 0; r < repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        t.outcome = simulate(scene, options);
        t.seconds = std::min(
            t.seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        if (t.outcome.status != RunStatus::ok) break;  // reported by the caller
        if (t.seconds > 0.2) break;  // slow runs are timed once
    }
    return t;
}

struct Setting {
    IntegratorKind integrator;
    int particles;
    double dt_s;
    bool full = false;
    bool is_default = false;
};

struct Measurement {
    Setting setting;
    SceneId scene;
    double apex_m, reference_m, error, seconds;
    long steps;  // the run's own and its flight look-ahead's: each costs a step
    bool unstable = false;
    double takeoff_s = 0;  // 0 when it did not take off
    long look_ahead_steps = 0;
};

std::string machine_description() {
    std::ifstream cpu("/proc/cpuinfo");
    std::string line, model = "unknown processor";
    while (std::getline(cpu, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

std::string build_description() {
    std::ostringstream out;
#if defined(__clang__)
    out << "clang " << __clang_major__ << "." << __clang_minor__;
#elif defined(__GNUC__)
    out << "g++ " << __GNUC__ << "." << __GNUC_MINOR__;
#endif
    out << ", " << RINGJUMP_BUILD_TYPE << " (" << RINGJUMP_BUILD_FLAGS << ")";
    return out.str();
}

const char* name(IntegratorKind kind) { return integrator_name(kind); }

// Every paper scene reaches its apex within 0.6 s of release (the dish at level 3, 1.17 m, at
// about 0.5 s); the explicit steps' runs are bounded by this, not by the default 2 s, which at
// a quarter of the explicit stable step would exceed the step limit (sim/model/limits.hpp).
constexpr double kPaperScenesMaxTime_s = 1.0;

// The settings of the study: the default integrator over steps and particle counts, the
// explicit baseline at fractions of its stable step, and the explicit full flight.
std::vector<Setting> study_settings(bool quick, double default_dt, const PhysicalConstants& constants) {
    std::vector<Setting> s;
    const double explicit_stable = estimate_explicit_stable_step(make_model(constants, 64));
    if (quick) {
        s.push_back({IntegratorKind::implicit, 64, 2e-5});
        s.push_back({IntegratorKind::implicit, 64, default_dt, false, true});
        return s;
    }
    for (double dt : {1e-4, 6e-5, 4e-5, 2e-5, default_dt, 1e-5, 5e-6, 2.5e-6})
        s.push_back({IntegratorKind::implicit, 64, dt, false, dt == default_dt});
    for (double dt : {4e-5, 2e-5, 1e-5, 5e-6}) s.push_back({IntegratorKind::implicit, 32, dt});
    for (double dt : {2e-5, 1e-5, 5e-6, 2.5e-6}) s.push_back({IntegratorKind::implicit, 128, dt});
    for (double fraction : {0.85, 0.75, 0.65, 0.5, 0.25})
        s.push_back({IntegratorKind::explicit_, 64, fraction * explicit_stable});
    return s;
}

std::string format_dt(double dt) {
    std::ostringstream out;
    out << std::setprecision(3) << dt;
    return out.str();
}

// One setting over the scenes: the largest and median error, times, and the dish at level 3.
struct Summary {
    Setting setting;
    double max_error = 0, median_error = 0, mean_seconds = 0, total_seconds = 0;
    double dish_seconds = -1, dish_error = -1, dish_takeoff_s = 0;
    long dish_steps = 0, dish_look_ahead_steps = 0, mean_steps = 0;
    int scenes = 0, unstable = 0;
};

// What the time targets would ask of a step, from this study's own measurements: the cost of
// a step at the defaults, and how the error grows with the step (the order fitted to the
// largest errors of the default integrator at N = 64).
void time_targets(std::ostream& md, const std::vector<Summary>& summaries, const Summary& defaults) {
    const double dt = defaults.setting.dt_s;
    const double step_us = 1e6 * defaults.dish_seconds / defaults.dish_steps;
    const long contact_steps = std::lround(defaults.dish_takeoff_s / dt);
    const long look_ahead = defaults.dish_look_ahead_steps;
    // Order: least squares of log(largest error) on log(dt) over the implicit N = 64 settings
    // from the default step up (finer ones approach the reference's own error).
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int count = 0;
    for (const Summary& s : summaries)
        if (s.setting.integrator == IntegratorKind::implicit && s.setting.particles == 64 &&
            s.setting.dt_s >= dt && s.unstable == 0 && s.max_error > 0) {
            const double x = std::log(s.setting.dt_s), y = std::log(s.max_error);
            sx += x, sy += y, sxx += x * x, sxy += x * y, ++count;
        }
    md << "\n## What the time targets ask of a step\n\n"
       << "- The dish at the defaults: " << defaults.dish_steps << " steps: "
       << contact_steps << " of " << format_dt(dt) << " s to take-off ("
       << 1e3 * defaults.dish_takeoff_s << " ms), "
       << defaults.dish_steps - look_ahead - contact_steps << " more in flight, and "
       << look_ahead << " of the look-ahead at " << kLookAheadStepFactor
       << " times the step (some of them in a look-ahead that found a landing); "
       << step_us << " us a step. A step solves the dampers, the ground, friction and the edge "
          "constraints together: a cyclic band system of 2N unknowns, factorised about once and "
          "solved one to three times a step.\n";
    if (count < 2) return;
    const double order = (count * sxy - sx * sy) / (count * sxx - sx * sx);
    auto error_at = [&](double step) { return defaults.max_error * std::pow(step / dt, order); };
    // Fewer steps means a proportionally larger step, the look-ahead's too.
    const double allowed_steps = 2e-3 / (step_us * 1e-6);
    const double dish_dt = dt * defaults.dish_steps / allowed_steps;
    md << "- The largest error over the scenes grows as dt^" << order << " from the default step "
          "up (least squares over " << count << " steps): the scheme is first order (backward "
          "Euler in the dampers and the ground, contacts that start and end within a step).\n"
       << "- 2 ms for the dish at " << step_us << " us a step allows " << std::lround(allowed_steps)
       << " steps: a step of " << format_dt(dish_dt) << " s, where the largest error would be about "
       << error_at(dish_dt) << ". At the default step it would take " << 2e3 / defaults.dish_steps
       << " us a step, " << step_us * defaults.dish_steps / 2e3 << " times less than measured.\n";
    if (defaults.scenes != 12) return;  // the 25 ms target is for the paper's 12
    const double scenes_steps = static_cast<double>(defaults.mean_steps) * defaults.scenes;
    const double scenes_step_us = 1e6 * defaults.total_seconds / scenes_steps;
    const double scenes_dt = dt * scenes_steps / (25e-3 / (scenes_step_us * 1e-6));
    md << "- 25 ms for the 12 scenes (" << std::lround(scenes_steps) << " steps at the default, "
       << scenes_step_us << " us a step) allows a step of " << format_dt(scenes_dt)
       << " s, where the largest error would be about " << error_at(scenes_dt) << ".\n";
}

// The damping table: the default settings' error with the bending and ground dampers far from
// the paper's, each scene against its own converged reference (the default step over 8,
// checked against over 4: first order, so their difference estimates the coarser one's error),
// on a grid dense enough to show the bands where the error of a step grows (b_bend from 0 to
// 1e-3, b_ground from 0 to 1e4). An undamped ground takes seventy times the steps (its bounce
// is resolved); its runs are timed once.
struct DampingRow {
    std::string constant;
    double value = 0, dt_s = 0;
    double worst_error = 0, worst_reference_error = 0;
    std::string worst_scene;
    double mean_ms = 0;
};

std::vector<DampingRow> damping_table(const std::vector<SceneId>& scenes, const SceneConstants& base,
                                      bool quick) {
    // --quick: a few values, and no undamped ground (its row alone takes minutes a scene).
    const std::vector<std::pair<std::string, std::vector<double>>> quick_sweeps = {
        {"b_bend", {0, 2e-5, 1.6e-4, 1e-3}}, {"b_ground", {10, 1e3}}};
    const std::vector<std::pair<std::string, std::vector<double>>> full_sweeps = {
        {"b_bend", {0, 2e-7, 1e-6, 2e-6, 3e-6, 4e-6, 5.2e-6, 6.9e-6, 9e-6, 1.2e-5, 1.6e-5, 2e-5,
                    2.7e-5, 3.6e-5, 4.8e-5, 6.3e-5, 8.3e-5, 9e-5, 1.05e-4, 1.15e-4, 1.25e-4,
                    1.45e-4, 1.6e-4, 1.9e-4, 2.5e-4, 3.3e-4, 4.4e-4, 5.8e-4, 7.6e-4, 1e-3}},
        {"b_ground", {0, 1, 3, 10, 20, 30, 50, 100, 300, 1e3, 3e3, 1e4}}};
    const auto& sweeps = quick ? quick_sweeps : full_sweeps;
    std::vector<DampingRow> rows;
    for (const auto& [constant, values] : sweeps)
        for (const double value : values) {
            PhysicalConstants c = base.physical;
            set_constant(c, constant, value);
            DampingRow row;
            row.constant = constant;
            row.value = value;
            for (const SceneId& id : scenes) {
                SceneRequest request;
                request.shape = id.shape;
                request.level = id.level;
                request.shape_widths = base.shape_widths;
                const Scene scene = make_scene(request, c);
                const double dt = default_time_step(scene.model);
                row.dt_s = dt;
                // A run at a step below 1e-6 s is timed once: it is long enough to time.
                const Timed t = timed_run(scene, RunOptions{}, dt < 1e-6 ? 1 : 3);
                RunOptions fine, finer;
                fine.dt_s = dt / 4;
                finer.dt_s = dt / 8;
                // Every scene's apex comes within a second; an elastic ground's finest reference
                // would pass the step limit over the default 2 s.
                fine.max_time_s = finer.max_time_s = 1.0;
                // And a step 1 % off the reference's: where a near-tie of contact events makes
                // the apex wander with the step (the cup at level 2 on a lightly damped ring),
                // the step over 4 can agree with the reference by chance; a nudged step shows it.
                RunOptions nudged = finer;
                nudged.dt_s = 0.99 * dt / 8;
                const double h4 = simulate(scene, fine).apex_height_m;
                const double h8 = simulate(scene, finer).apex_height_m;
                const double h8_nudged = simulate(scene, nudged).apex_height_m;
                const double error = std::abs(t.outcome.apex_height_m - h8) / h8;
                if (error >= row.worst_error) row.worst_scene = id.label();
                row.worst_error = std::max(row.worst_error, error);
                row.worst_reference_error =
                    std::max({row.worst_reference_error, std::abs(h4 - h8) / h8,
                              std::abs(h8_nudged - h8) / h8});
                row.mean_ms += 1e3 * t.seconds / static_cast<double>(scenes.size());
            }
            rows.push_back(row);
            std::cerr << "." << std::flush;
        }
    return rows;
}

void write_damping_table(std::ostream& md, const std::vector<DampingRow>& rows,
                         const std::vector<SceneId>& scenes) {
    md << "\n## Every damping at the defaults\n\n"
       << "The default settings (implicit, N = 64, the default step for the model, "
          "`default_time_step`: " << kDefaultTimeStep_s << " s, or at most max("
       << kBendingDampingShare << " tau, " << kUndampedBendingPhase
       << " / omega_max) for the ring's bending (tau = b_bend / k_bend, omega_max its fastest "
          "mode), max(" << kGroundDampingShare << " zeta, " << kGroundBouncePhase
       << ") / omega for a particle on the ground (zeta its damping ratio), and, where the "
          "ring's ovalling mode has a damping ratio zeta_2 above " << kDampedRampStart
       << ", down linearly to " << kDampedStepFactor << " of the default at zeta_2 = "
       << kDampedRatio << " (beyond, the default over 1 + " << kDampedStepGain << " (zeta_2 - "
       << kDampedRatio << ") where smaller)"
       << ") with one damper far from the paper's, the other at the paper's value, on ";
    for (const SceneId& id : scenes) md << id.label() << " ";
    md << "against each scene's own reference at the step over 8 (its own error estimated "
          "from the step over 4 and from a step 1 % shorter than the reference's, the larger "
          "difference: a near-tie of contact events makes an apex wander with the step, and the "
          "nudged step shows it).\n\n"
       << "| constant | value | step [s] | largest error | on | reference's own error | mean time [ms] |\n"
       << "| --- | --- | --- | --- | --- | --- | --- |\n";
    for (const DampingRow& r : rows)
        md << "| " << r.constant << " | " << r.value << " | " << format_dt(r.dt_s) << " | "
           << r.worst_error << " | " << r.worst_scene << " | " << r.worst_reference_error << " | "
           << r.mean_ms << " |\n";
    md << "\nAn entry whose reference's own error is not well below 1e-3 is not resolved by "
          "this table: there the apex itself does not converge at the finest steps tried.\n";
    std::ostringstream above;
    for (const DampingRow& r : rows)
        if (r.worst_error > 1e-3)
            above << (above.tellp() > 0 ? "; " : "") << r.constant << " = " << r.value << ": "
                  << r.worst_error << " on " << r.worst_scene << " at " << format_dt(r.dt_s) << " s";
    // The last of equals (the paper's constants appear in both sweeps).
    const auto worst = std::max_element(rows.rbegin(), rows.rend(), [](const DampingRow& a, const DampingRow& b) {
        return a.worst_error < b.worst_error;
    });
    if (worst != rows.rend())
        md << "\nThe largest error in the table: " << worst->worst_error << ", " << worst->constant
           << " = " << worst->value << " on " << worst->worst_scene << " at "
           << format_dt(worst->dt_s) << " s (target 1e-3).\n";
    if (above.tellp() > 0)
        md << "\nAbove 1e-3: " << above.str() << ". The scheme is first order, and its error at a "
              "given step scatters from scene to scene and from constant to constant as contacts "
              "start and end at other points of a step; the step rule follows the damping's time "
              "scales, not that scatter.\n";
}

// The same scenes run by a ringjump program of an earlier commit (--baseline), each the fastest
// of three as it measures itself, beside this build's.
struct BaselineRow {
    SceneId scene;
    double old_ms = 0, new_ms = 0, old_apex_m = 0, new_apex_m = 0;
};

std::vector<BaselineRow> baseline_comparison(const std::string& program,
                                             const std::vector<SceneId>& scenes) {
    std::vector<BaselineRow> rows;
    for (const SceneId& id : scenes) {
        BaselineRow row{id};
        row.old_ms = 1e300;
        for (int repeat = 0; repeat < 3; ++repeat) {
            const std::string command = "'" + program + "' simulate --shape " + id.shape +
                                        " --level " + std::to_string(id.level) + " --json";
            FILE* pipe = popen(command.c_str(), "r");
            if (!pipe) throw InputError("--baseline: cannot run '" + program + "'");
            std::string text;
            char buffer[4096];
            while (std::size_t got = std::fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, got);
            if (pclose(pipe) != 0) throw InputError("--baseline: '" + command + "' failed");
            nlohmann::json outcome;
            try {
                outcome = nlohmann::json::parse(text);
                row.old_ms = std::min(row.old_ms, 1e3 * outcome.at("wall_time_s").get<double>());
                row.old_apex_m = outcome.at("apex_height_m").get<double>();
            } catch (const nlohmann::json::exception&) {
                throw InputError("--baseline: '" + command + "' did not print an outcome");
            }
        }
        const Timed t = timed_run(make(id, 64, SceneConstants{}), RunOptions{}, 3);
        row.new_ms = 1e3 * t.seconds;
        row.new_apex_m = t.outcome.apex_height_m;
        rows.push_back(row);
    }
    return rows;
}

void write_baseline(std::ostream& md, const std::string& program, const std::vector<BaselineRow>& rows) {
    double old_total = 0, new_total = 0, worst_change = 0;
    for (const BaselineRow& r : rows) {
        old_total += r.old_ms;
        new_total += r.new_ms;
        worst_change = std::max(worst_change, std::abs(r.new_apex_m - r.old_apex_m) / r.old_apex_m);
    }
    md << "\n## The old default beside the new, same machine, same run\n\n"
       << "`" << program << "` (an earlier build) and this one, each scene at the default "
          "settings, the fastest of three runs as each program times itself.\n\n"
       << "| scene | old [ms] | new [ms] | speed-up |\n| --- | --- | --- | --- |\n";
    for (const BaselineRow& r : rows)
        md << "| " << r.scene.label() << " | " << r.old_ms << " | " << r.new_ms << " | "
           << r.old_ms / r.new_ms << " |\n";
    md << "| all | " << old_total << " | " << new_total << " | " << old_total / new_total << " |\n"
       << "\nThe apexes of the two agree to " << worst_change << " (relative, the largest "
          "difference over the scenes).\n";
}

int work_precision(const BenchOptions& options) {
    const std::vector<SceneId> scenes = parse_scenes(options.scenes);
    if (!options.baseline.empty() && !options.constants.file.empty())
        throw InputError("--baseline with --constants: the earlier program is timed on the paper's "
                         "constants only (it may not read constants files); drop one");
    const SceneConstants constants = options.constants.choose();
    const double default_dt = default_time_step(make_model(constants.physical, 64));
    const std::vector<Setting> settings = study_settings(options.quick, default_dt, constants.physical);
    const double reference_dt = options.quick ? 2.5e-6 : 1.25e-6;

    // Converged references, per scene and particle count: the default integrator at the finest
    // step, checked by Richardson against twice that step (first order: the difference
    // estimates the reference's own error).
    std::map<std::pair<std::string, int>, std::pair<double, double>> reference;  // value, error
    std::vector<Measurement> rows;
    std::cerr << "bench: references";
    for (const Setting& setting : settings) {
        for (const SceneId& id : scenes) {
            const auto key = std::make_pair(id.label(), setting.particles);
            if (reference.count(key)) continue;
            const Scene scene = make(id, setting.particles, constants);
            RunOptions fine, half;
            fine.dt_s = reference_dt;
            half.dt_s = 2 * reference_dt;
            const double h_fine = simulate(scene, fine).apex_height_m;
            const double h_half = simulate(scene, half).apex_height_m;
            reference[key] = {h_fine, std::abs(h_half - h_fine) / h_fine};
            std::cerr << "." << std::flush;
        }
    }
    std::cerr << "\nbench: settings";
    for (const Setting& setting : settings) {
        for (const SceneId& id : scenes) {
            const Scene scene = make(id, setting.particles, constants);
            RunOptions run;
            run.integrator = setting.integrator;
            run.dt_s = setting.dt_s;
            run.max_time_s = kPaperScenesMaxTime_s;
            const Timed t = timed_run(scene, run, 3);
            const double ref = reference[{id.label(), setting.particles}].first;
            const bool unstable = t.outcome.status != RunStatus::ok;
            rows.push_back({setting, id, unstable ? 0.0 : t.outcome.apex_height_m, ref,
                            unstable ? 0.0 : std::abs(t.outcome.apex_height_m - ref) / ref,
                            t.seconds, t.outcome.steps + t.outcome.look_ahead_steps, unstable,
                            t.outcome.took_off ? t.outcome.takeoff_time_s : 0.0,
                            t.outcome.look_ahead_steps});
            if (unstable) std::cerr << "\n  " << id.label() << " at " << setting.dt_s << " s: " << t.outcome.message << "\n";
        }
        std::cerr << "." << std::flush;
    }
    // The plain baseline: explicit, every step of the flight too, on the dish at level 3, at
    // the same accuracy as the default settings there: its largest step whose error on the
    // dish is no larger than theirs (the flight skip does not change the apex, so the runs
    // above tell). Half its stable step when no setting tells.
    const SceneId dish{"dish", 3};
    const Scene dish_scene = make(dish, 64, constants);
    const double explicit_stable = estimate_explicit_stable_step(dish_scene.model);
    RunOptions baseline;
    baseline.integrator = IntegratorKind::explicit_;
    baseline.dt_s = 0.5 * explicit_stable;
    baseline.full = true;
    baseline.max_time_s = kPaperScenesMaxTime_s;
    double default_dish_error = -1;
    for (const Measurement& m : rows)
        if (m.setting.is_default && m.scene.label() == dish.label()) default_dish_error = m.error;
    if (default_dish_error >= 0) {
        double matched = 0;
        for (const Measurement& m : rows)
            if (m.setting.integrator == IntegratorKind::explicit_ && m.scene.label() == dish.label() &&
                !m.unstable && m.error <= default_dish_error)
                matched = std::max(matched, m.setting.dt_s);
        if (matched > 0) baseline.dt_s = matched;
    }
    double baseline_seconds = 0, baseline_error = 0;
    if (!options.quick) {
        std::cerr << "\nbench: the explicit full-flight baseline on the dish at level 3";
        const Timed t = timed_run(dish_scene, baseline, 1);
        RunOptions fine;
        fine.dt_s = reference_dt;
        const double ref = simulate(dish_scene, fine).apex_height_m;
        baseline_seconds = t.seconds;
        baseline_error = std::abs(t.outcome.apex_height_m - ref) / ref;
        rows.push_back({{IntegratorKind::explicit_, 64, *baseline.dt_s, true}, dish,
                        t.outcome.apex_height_m, ref, baseline_error, t.seconds, t.outcome.steps});
    }
    std::cerr << "\n";

    // Per setting: the largest and median error over the scenes, the mean time.
    std::vector<Summary> summaries;
    for (const Setting& setting : settings) {
        Summary s{setting};
        std::vector<double> errors;
        for (const Measurement& m : rows)
            if (m.setting.integrator == setting.integrator && m.setting.particles == setting.particles &&
                m.setting.dt_s == setting.dt_s && !m.setting.full) {
                if (m.unstable) {
                    ++s.unstable;
                    continue;
                }
                errors.push_back(m.error);
                s.max_error = std::max(s.max_error, m.error);
                s.total_seconds += m.seconds;
                s.mean_steps += m.steps;
                if (m.scene.label() == "dish:3") {
                    s.dish_seconds = m.seconds;
                    s.dish_error = m.error;
                    s.dish_steps = m.steps;
                    s.dish_look_ahead_steps = m.look_ahead_steps;
                    s.dish_takeoff_s = m.takeoff_s;
                }
            }
        s.scenes = static_cast<int>(errors.size());
        if (errors.empty()) errors.push_back(0);
        std::sort(errors.begin(), errors.end());
        s.median_error = errors[errors.size() / 2];
        s.mean_seconds = s.total_seconds / errors.size();
        s.mean_steps /= static_cast<long>(errors.size());
        summaries.push_back(s);
    }

    std::filesystem::create_directories(options.results_dir);
    const std::string csv_path = options.results_dir + "/work-precision.csv";
    {
        std::ostringstream csv;
        csv << "# made by: ringjump bench" << (options.quick ? " --quick" : "") << " (" << provenance()
            << "; " << options.constants.describe() << "); machine: "
            << machine_description() << "; build: " << build_description() << "\n"
            << "integrator,particles,dt_s,full_flight,scene,apex_height_m,reference_m,"
               "relative_error,wall_time_s,steps,unstable\n"
            << std::setprecision(10);
        for (const Measurement& m : rows)
            csv << name(m.setting.integrator) << ',' << m.setting.particles << ',' << m.setting.dt_s
                << ',' << (m.setting.full ? 1 : 0) << ',' << m.scene.label() << ',' << m.apex_m << ','
                << m.reference_m << ',' << m.error << ',' << m.seconds << ',' << m.steps << ','
                << (m.unstable ? 1 : 0) << '\n';
        write_file_atomically(csv_path, csv.str());
    }
    draw_figure("plot_work_precision.py", {csv_path, options.results_dir + "/work-precision.png"});

    // Cheapest setting of each integrator (N = 64) meeting 1e-3 on every scene.
    auto cheapest = [&](IntegratorKind kind) -> const Summary* {
        const Summary* best = nullptr;
        for (const Summary& s : summaries)
            if (s.setting.integrator == kind && s.setting.particles == 64 && s.unstable == 0 &&
                s.max_error <= 1e-3 &&
                (!best || s.mean_seconds < best->mean_seconds))
                best = &s;
        return best;
    };
    const Summary* defaults = nullptr;
    for (const Summary& s : summaries)
        if (s.setting.is_default) defaults = &s;
    double worst_reference = 0;
    std::map<int, std::pair<double, std::string>> worst_reference_by_n;  // N -> error, scene
    for (const auto& [key, value] : reference) {
        worst_reference = std::max(worst_reference, value.second);
        auto& worst = worst_reference_by_n[key.second];
        if (value.second >= worst.first) worst = {value.second, key.first};
    }

    std::ostringstream md;
    md << std::setprecision(3);
    md << "# Work against precision\n\n"
       << "Made by `ringjump bench" << (options.quick ? " --quick" : "") << "` (" << provenance()
       << "; " << options.constants.describe() << ") on " << machine_description()
       << "; build " << build_description() << ". One run at a time on one core; each time is the "
          "fastest of up to three runs of one evaluation (release to apex).\n\n"
       << "Error: relative apex error against a converged reference at the same particle count: "
          "the default integrator at dt = " << reference_dt << " s, Richardson-checked against "
       << 2 * reference_dt << " s (their largest difference over the scenes, an estimate of the "
          "reference's own error: " << worst_reference << "). By particle count:";
    for (const auto& [n, worst] : worst_reference_by_n)
        md << " N = " << n << ": " << worst.first << " (" << worst.second << ");";
    md << " an error below the reference's own is not resolved by this study: read those "
          "entries as 'at most about that'.\n\n"
       << "Steps count the flight look-ahead's (RunOptions::look_ahead) with the run's own.\n\n"
       << "| integrator | N | dt [s] | largest error | median error | mean time [ms] | mean steps | dish 3 [ms] | unstable |\n"
       << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const Summary& s : summaries)
        md << "| " << name(s.setting.integrator) << (s.setting.is_default ? " (default)" : "") << " | "
           << s.setting.particles << " | " << format_dt(s.setting.dt_s) << " | " << s.max_error << " | "
           << s.median_error << " | " << 1e3 * s.mean_seconds << " | " << s.mean_steps << " | "
           << 1e3 * s.dish_seconds << " | " << s.unstable << " |\n";
    md << "\nScenes: ";
    for (const SceneId& id : scenes) md << id.label() << " ";
    md << "\n\n## What the defaults give\n\n";
    if (defaults) {
        md << "- Default settings (implicit, N = 64, dt = " << format_dt(defaults->setting.dt_s)
           << " s): largest relative apex error over the scenes **" << defaults->max_error
           << "** (target 1e-3), median " << defaults->median_error << ".\n"
           << "- All " << scenes.size() << " scenes together: **" << 1e3 * defaults->total_seconds
           << " ms** on one core (target for the 12: 25 ms).\n";
        if (defaults->dish_seconds >= 0)
            md << "- The dish at level 3: **" << 1e3 * defaults->dish_seconds << " ms** (target 2 ms), error "
               << defaults->dish_error << ".\n";
    }
    if (!options.quick) {
        md << "\n## Speed-up over the plain baseline\n\n"
           << "- Plain explicit baseline, full flight, dish at level 3, at the same accuracy: "
              "its largest step in this study whose error on the dish is no larger than the "
              "default's, dt = " << format_dt(*baseline.dt_s) << " s ("
           << *baseline.dt_s / explicit_stable << " of its stable step): " << baseline_seconds
           << " s, error " << baseline_error << ".\n";
        if (defaults && defaults->dish_seconds > 0)
            md << "- Default settings on the same scene: " << 1e3 * defaults->dish_seconds << " ms, error "
               << defaults->dish_error << ": **" << std::setprecision(4)
               << baseline_seconds / defaults->dish_seconds << std::setprecision(3)
               << " times faster** (target 1000).\n";
        const Summary* fast = cheapest(IntegratorKind::implicit);
        const Summary* slow = cheapest(IntegratorKind::explicit_);
        if (fast && slow)
            md << "- At equal error (1e-3 on every scene), the cheapest setting of each (shortcuts on): "
               << "implicit dt = " << format_dt(fast->setting.dt_s) << " s, " << 1e3 * fast->mean_seconds
               << " ms a scene; explicit dt = " << format_dt(slow->setting.dt_s) << " s, "
               << 1e3 * slow->mean_seconds << " ms a scene: **" << slow->mean_seconds / fast->mean_seconds
               << " times faster**.\n";
        else
            md << "- At equal error (1e-3 on every scene): "
               << (fast ? "" : "no implicit setting reaches it; ") << (slow ? "" : "no explicit setting reaches it")
               << "\n";
    }
    if (defaults && defaults->dish_steps > 0 && !options.quick) time_targets(md, summaries, *defaults);
    if (!options.baseline.empty()) {
        std::cerr << "bench: the baseline program\n";
        write_baseline(md, options.baseline, baseline_comparison(options.baseline, scenes));
    }
    {
        std::cerr << "bench: the damping table";
        // Every scene of the study: the error scatters from scene to scene by a factor of
        // about 2, and the worst is not always at level 3.
        const std::vector<SceneId> damping_scenes =
            options.quick ? std::vector<SceneId>{scenes.front()} : scenes;
        const std::vector<DampingRow> damping = damping_table(damping_scenes, constants, options.quick);
        std::cerr << "\n";
        write_damping_table(md, damping, damping_scenes);
    }
    md << "\n![work against precision](work-precision.png)\n";
    write_file_atomically(options.results_dir + "/work-precision.md", md.str());
    std::cout << md.str();
    return 0;
}

int stress_suite(const BenchOptions& options) {
    std::mt19937 random(options.seed);
    const int runs = options.quick ? 24 : options.stress_runs;
    std::map<StressVerdict, int> verdicts;
    std::map<int, std::map<StressVerdict, int>> by_particles;
    std::vector<std::string> failures, instabilities;
    int nonuniform = 0;
    const auto start = std::chrono::steady_clock::now();
    std::cerr << "stress: " << runs << " random cases";
    for (int i = 0; i < runs; ++i) {
        const StressCase c = random_stress_case(random, options.quick ? 64 : 512, true);
        const StressResult r = run_stress_case(c);
        ++verdicts[r.verdict];
        ++by_particles[c.particles][r.verdict];
        nonuniform += !c.constants.uniform();
        if (r.verdict == StressVerdict::failed) failures.push_back(c.describe() + ": " + r.message);
        if (r.verdict == StressVerdict::unstable && instabilities.size() < 8)
            instabilities.push_back(c.describe() + ": " + r.message);
        if (i % 10 == 0) std::cerr << "." << std::flush;
    }
    std::cerr << "\n";

    // Steps above the estimated stable step (which ignores the implicit dampers, so it is
    // conservative): each run must either be reported unstable, naming the stable step, or end
    // with a finite outcome that gained no energy.
    int too_large = 0, too_large_reported = 0, too_large_fine = 0;
    for (int particles : {16, 64, 256}) {
        for (double factor : {3.0, 10.0, 30.0}) {
            const Model model = make_model(PhysicalConstants{}, particles);
            RunOptions run;
            run.dt_s = factor * estimate_stable_step(model);
            const Outcome o = simulate({model, oval_shape(model, 0.05)}, run);
            ++too_large;
            const bool reported = o.status == RunStatus::unstable &&
                                  o.message.find("largest stable step") != std::string::npos;
            const bool fine = o.status == RunStatus::ok && std::isfinite(o.apex_height_m) &&
                              o.max_energy_gain <= run.energy_growth_tolerance;
            if (reported) ++too_large_reported;
            else if (fine) ++too_large_fine;
            else
                failures.push_back("N = " + std::to_string(particles) + ", dt = " +
                                   std::to_string(factor) + " x the estimate: neither reported nor sound");
        }
    }
    // The ground's omega dt at the default step, for the ring of the long runs.
    const Model long_run_model = make_model(PhysicalConstants{}, 32);
    const double default_omega_dt =
        kDefaultTimeStep_s * std::sqrt(long_run_model.k_ground / long_run_model.particle_mass_kg);
    // Long undamped runs: no drift.
    const double long_seconds = options.quick ? 1.0 : 10.0;
    // The undamped ground is a stiff spring with nothing to damp it: its period is resolved
    // at 2e-6 s (omega dt = 0.24); at 1e-5 s (omega dt = 1.2) a bouncing ring's energy error
    // grows from bounce to bounce (4 % to 7 % over a second, measured).
    const double long_dt = 2e-6;
    const LongRunDrift drift = undamped_long_run(32, long_seconds, long_dt, true);
    const LongRunDrift flight = undamped_long_run(32, long_seconds, 1e-5, false);
    // The same scene twice: bit for bit.
    std::mt19937 again(options.seed + 1);
    const StressCase c = random_stress_case(again, 64);
    const StressResult a = run_stress_case(c), b = run_stress_case(c);
    const bool identical = a.outcome.apex_height_m == b.outcome.apex_height_m &&
                           a.outcome.steps == b.outcome.steps &&
                           a.outcome.energy_residual == b.outcome.energy_residual;
    if (!identical) failures.push_back("the same case twice gave different outcomes");
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::ostringstream md;
    md << std::setprecision(3);
    md << "# Stability under stress\n\n"
       << "Made by `ringjump bench --stress" << (options.quick ? " --quick" : "") << "` (" << provenance()
       << ", seed "
       << options.seed << ") on " << machine_description() << ", in " << seconds << " s.\n\n"
       << "## Random cases\n\n"
       << runs << " cases: a random Fourier profile (modes 2-6) at 0.005-0.2 J (halved up to six "
          "times until the shape is valid), N from 16 to 512, k_ground 1e4-1e9 N/m, b_ground "
          "0-1e4 N s/m, mu_static 0-2 with mu_kinetic below it, b_bend 0-1e-3 N m s/rad (at N = "
          "64), " << nonuniform << " of the rings not uniform (a stretch over 2-30 % of the "
          "ring 0.1 to 10 times as stiff, damped and heavy as the strip, and a payload of up to "
          "twice the strip's mass), the default integrator at half its estimated stable step (at most "
       << kDefaultTimeStep_s << " s), run for at most 50 ms or 20000 steps.\n\n"
       << "| N | finite outcome | finite, numerically lossy | instability reported | no valid shape | failed |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& [n, counts] : by_particles) {
        auto get = [&](StressVerdict v) { const auto it = counts.find(v); return it == counts.end() ? 0 : it->second; };
        md << "| " << n << " | " << get(StressVerdict::finite) << " | "
           << get(StressVerdict::finite_lossy) << " | " << get(StressVerdict::unstable)
           << " | " << get(StressVerdict::invalid_shape) << " | " << get(StressVerdict::failed) << " |\n";
    }
    md << "\nA *finite outcome* has every number finite and its energy balance within the "
          "tolerance throughout; *numerically lossy* ones gained no energy but the step lost more "
          "than the tolerance (2 % of dU): too coarse for their constants, typically an undamped "
          "stiff ground (b_ground near 0, k_ground high) whose bounce the step does not resolve; "
          "an *instability reported* ended with the simulator's error (a "
          "legitimate end: what matters is that it says so). *Failed* would be a NaN, energy grown "
          "unreported, a crash or an exception.\n";
    if (!instabilities.empty()) {
        md << "\nReported instabilities (first " << instabilities.size() << "):\n\n";
        for (const std::string& m : instabilities) md << "- " << m << "\n";
    }
    md << "\n## Steps too large\n\n" << too_large
       << " runs at 3, 10 and 30 times the estimated stable step (N = 16, 64, 256; the estimate "
          "ignores the implicit dampers, so it is conservative): "
       << too_large_reported << " reported unstable with the message naming the largest stable "
          "step, " << too_large_fine << " ran to a finite outcome without gaining energy, "
       << too_large - too_large_reported - too_large_fine << " did neither.\n"
       << "\n## Long runs without damping\n\n"
       << "N = 32, no damper, no friction, an undamped ground, the ring dropped from 2 cm and "
          "bouncing for " << long_seconds << " s (" << drift.steps << " steps of " << long_dt
       << " s, which resolves the undamped ground spring: omega dt = 0.24). Largest "
          "imbalance of the energy ledger, as a fraction of the total energy: " << drift.early
       << " in the first tenth of the run, " << drift.late << " in the last; whole-step energy "
       << drift.whole_step_early << " and " << drift.whole_step_late
       << (drift.late <= 2 * drift.early && drift.late <= RunOptions{}.energy_growth_tolerance
               ? ". Bounded, no drift.\n"
               : ". **It drifts.**\n")
       << "At the default " << kDefaultTimeStep_s
       << " s the same undamped bounce is not resolved (omega dt = " << default_omega_dt
       << ") and its energy error grows from bounce to bounce; the paper's ground is overdamped, "
          "where that step is fine.\n"       << "\nThe same ring vibrating in free flight for " << long_seconds << " s at 1e-5 s ("
       << flight.steps << " steps): ledger imbalance " << flight.early << " in the first tenth, "
       << flight.late << " in the last; whole-step energy " << flight.whole_step_early << " and "
       << flight.whole_step_late
       << (flight.late <= 2 * flight.early ? ". Bounded, no drift.\n" : ". **It drifts.**\n")
       << "\n## Determinism\n\nThe same case run twice: " << (identical ? "bit-identical" : "**different**")
       << ". (Across thread counts: `tests/cli_test.sh` runs `reproduce` on 1 and 2 threads and "
          "compares every number.)\n"
       << "\n## Failures\n\n";
    if (failures.empty()) md << "None.\n";
    for (const std::string& f : failures) md << "- " << f << "\n";

    std::filesystem::create_directories(options.results_dir);
    write_file_atomically(options.results_dir + "/stability.md", md.str());
    std::cout << md.str();
    return failures.empty() ? 0 : 1;
}

}  // namespace

// What the self-contact costs where it never acts: each scene with the feature (the watch and
// the forces) and without it, alternately, the fastest of `repeats` each; the ratio of the sums.
int self_contact_cost(const BenchOptions& options) {
    const std::vector<SceneId> scenes = parse_scenes(options.scenes);
    const SceneConstants constants = options.constants.choose();
    const int repeats = options.quick ? 3 : 9;
    RunOptions with, without;
    without.self_contact = false;
    without.watch_self_clearance = false;
    std::printf("scene      with [ms]  without [ms]  ratio  same apex  self-contact\n");
    double total_with = 0, total_without = 0;
    bool all_same = true;
    for (const SceneId& id : scenes) {
        const Scene scene = make(id, 64, constants);
        double best_with = 1e300, best_without = 1e300;
        Outcome on, off;
        for (int r = 0; r < repeats; ++r) {
            on = simulate(scene, with);
            off = simulate(scene, without);
            best_with = std::min(best_with, on.wall_time_s);
            best_without = std::min(best_without, off.wall_time_s);
        }
        const bool same = on.apex_height_m == off.apex_height_m && on.steps == off.steps;
        all_same &= same;
        total_with += best_with;
        total_without += best_without;
        std::printf("%-9s  %9.2f  %12.2f  %5.3f  %9s  %s\n", id.label().c_str(), 1e3 * best_with,
                    1e3 * best_without, best_with / best_without, same ? "yes" : "NO",
                    on.self_contact ? "yes" : "no");
    }
    std::printf("all        %9.2f  %12.2f  %5.3f  %9s   (%s, fastest of %d each, alternating)\n",
                1e3 * total_with, 1e3 * total_without, total_with / total_without,
                all_same ? "yes" : "NO", provenance().c_str(), repeats);
    return all_same ? 0 : 1;
}

int bench(const BenchOptions& options) {
    if (options.self_contact_cost) return self_contact_cost(options);
    prepare_output_folder(options.results_dir, "--results");
    if (options.stress) return stress_suite(options);
    return work_precision(options);
}

void setup_bench(CLI::App& app) {
    auto o = std::make_shared<BenchOptions>();
    CLI::App* command = app.add_subcommand(
        "bench", "run time against error over the paper's scenes (or --stress: the stability suite)");
    const auto ring = add_constants_file_and_ring(*command, o->constants.file);
    command->add_option("--scenes", o->scenes, "SHAPE:LEVEL,... (default: the 12 paper scenes)");
    command->add_option("--results", o->results_dir, "output folder")->capture_default_str();
    command->add_flag("--quick", o->quick, "a few settings only (a smoke test)");
    command->add_flag("--stress", o->stress, "the stability stress suite");
    command->add_flag("--self-contact-cost", o->self_contact_cost,
                      "time the scenes with and without self-contact (prints; writes nothing)");
    command->add_option("--runs", o->stress_runs, "random cases of the stress suite")
        ->capture_default_str();
    command->add_option("--seed", o->seed, "seed of the stress suite")->check(seed_range(std::numeric_limits<unsigned>::max()))->capture_default_str();
    command->add_option("--baseline", o->baseline,
                        "a ringjump program of an earlier commit, timed on the same scenes");
    examples(*command, {"bench --quick", "bench --scenes dish:3,cap:1 --results bench-out",
                        "bench --stress --runs 30"});
    on_run(*command, [o, ring] {
        o->constants.ring = ring->description();
        return bench(*o);
    });
}

}  // namespace ringjump::commands
