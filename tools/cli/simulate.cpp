// `ringjump simulate`: one jump, its outcome as a summary or JSON, and its recording.

#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/io/shape_files.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/step/explicit_integrator.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

using ringjump::InputError;
using Json = nlohmann::ordered_json;
using ringjump::outcome_json;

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
    ModelOptions model;  // the constants and the ring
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
    if (conversion_reported(r))
        std::cout << "conversion       " << r.conversion * 100 << " % (M g dh / dU); paper's "
                  << "convention " << r.conversion_paper * 100 << " %\n";
    else
        std::cout << "conversion       none: " << r.stored_energy_J << " J stored, under the floor of "
                  << kMinStoredEnergy_J << " J (a circle's rounding, nothing to convert)\n";
    std::cout << "ground impulse   " << r.ground_impulse_Ns * 1e3 << " mN s\n";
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
    const ringjump::ChosenConstants constants = o.model.choice(o.scene.shape).choose();
    ringjump::SceneRequest request = o.scene;
    request.shape_widths = constants.shape_widths;
    const ringjump::Scene scene = ringjump::make_scene(request, constants.physical);
    say_resample_notes(scene);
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

void setup_simulate(CLI::App& app) {
    auto options = std::make_shared<SimulateOptions>();
    SimulateOptions& sim = *options;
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
    sim.model.add_to(*simulate);
    examples(*simulate, {"simulate --shape dish --level 3",
                         "simulate --shape my-profile.json --energy 0.05 --json",
                         "simulate --shape my-traced-ring.csv --record out/",
                         "simulate --shape traced-outline.csv --resample --units mm --smooth 5e-4"});
    on_run(*simulate, [options] { return run_simulate(*options); });
}

}  // namespace ringjump::commands
