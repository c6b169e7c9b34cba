// `ringjump render`: simulates one scene with recording, the whole flight step by step, and
// draws it (tools/plots/render.py): a strip of the jump, an animation, the ground force and impulse,
// the energies, and the shape with its curvature profile.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

#include "commands.hpp"
#include "options.hpp"
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace ringjump::commands {

int render(const RenderOptions& o) {
    if (o.scene.particles && (*o.scene.particles < 8 || *o.scene.particles > kMaxParticles))
        throw InputError("--particles " + std::to_string(*o.scene.particles) + ": must be from 8 to " +
                         std::to_string(kMaxParticles));
    if (o.record_every < 1) throw InputError("--record-every " + std::to_string(o.record_every) + ": must be at least 1");
    prepare_output_folder(o.out_dir, "--out");
    SceneRequest request = o.scene;
    ConstantsChoice choice = o.constants;
    choice.problem_ring = ring_of_shape(o.scene.shape);
    const ChosenConstants constants = choice.choose();
    request.shape_widths = constants.shape_widths;
    const Scene scene = make_scene(request, constants.physical);
    say_resample_notes(scene);
    RunOptions run;
    run.dt_s = o.dt_s;
    run.full = true;  // the flight is what a picture shows
    run.record_every = o.record_every;
    run.self_contact = !o.no_self_contact;
    Recording recording;
    const Outcome outcome = simulate(scene, run, &recording);
    if (outcome.status != RunStatus::ok) {
        std::cerr << "ringjump: unstable: " << outcome.message << "\n";
        return 3;
    }
    write_recording(o.out_dir, recording);
    write_shape_csv(o.out_dir + "/initial_shape.csv", scene.initial_position);
    auto document = outcome_json(outcome);
    if (scene.hold) document["hold"] = hold_json(*scene.hold);  // render.py draws the threads
    if (scene.resample) document["resample"] = resample_json(*scene.resample);
    if (!scene.model.uniform) {  // render.py marks the segments and payloads, weighs the centre
        document["ring"] = ring_section(scene.model.constants);
        document["particle_masses_kg"] = std::vector<double>(scene.model.mass_kg.data(),
                                                             scene.model.mass_kg.data() + scene.model.particles);
    }
    write_file_atomically(o.out_dir + "/outcome.json", document.dump(2) + "\n");
    draw_figure("render.py", {o.out_dir, "--title", o.title.empty() ? o.scene.shape : o.title});
    if (!o.quiet)
        std::cout << "render: " << o.scene.shape << " jumped " << outcome.apex_height_m * 1e3
                  << " mm; wrote strip.png, jump.gif, force.png, energies.png, shape.png and the "
                     "recording into " << o.out_dir << "\n";
    return 0;
}

void setup_render(CLI::App& app) {
    auto o = std::make_shared<RenderOptions>();
    CLI::App* command = app.add_subcommand(
        "render", "simulate one jump and draw it: strip, animation, force, energies, shape");
    const auto ring = add_constants_file_and_ring(*command, o->constants.file);
    command->add_option("--shape", o->scene.shape,
                        "oval, cap, cup, peanut, dish, a shape problem (.json) or coordinates (.csv)")
        ->capture_default_str();
    add_scene_options(*command, o->scene);
    command->add_option("--out", o->out_dir, "folder for the figures and the recording")
        ->capture_default_str();
    command->add_option("--title", o->title, "title of the figures (default: the shape)");
    command->add_option("--dt", o->dt_s, "time step [s] (default: the model's own, as simulate)");
    command->add_option("--record-every", o->record_every, "steps between recorded frames")
        ->capture_default_str();
    command->add_flag("--no-self-contact", o->no_self_contact,
                      "no self-contact forces: the strip may pass through itself");
    command->add_flag("--quiet", o->quiet, "no summary line");
    examples(*command, {"render --shape dish --level 3 --out dish-render",
                        "render --shape results/optimal-level3.json --out best"});
    on_run(*command, [o, ring] {
        o->constants.ring = ring->description();
        return render(*o);
    });
}

}  // namespace ringjump::commands
