// `ringjump render`: simulates one scene with recording, the whole flight step by step, and
// draws it (tools/render.py): a strip of the jump, an animation, the ground force and impulse,
// the energies, and the shape with its curvature profile.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "errors.hpp"
#include "problem.hpp"
#include "shapes.hpp"
#include "simulate.hpp"

namespace ringjump::commands {

int render(const RenderOptions& o) {
    const Scene scene = make_scene(o.scene, PhysicalConstants{});
    RunOptions run;
    run.dt_s = o.dt_s;
    run.full = true;  // the flight is what a picture shows
    run.record_every = o.record_every;
    Recording recording;
    const Outcome outcome = simulate(scene, run, &recording);
    if (outcome.status != RunStatus::ok) {
        std::cerr << "ringjump: unstable: " << outcome.message << "\n";
        return 3;
    }
    write_recording(o.out_dir, recording);
    write_shape_csv(o.out_dir + "/initial_shape.csv", scene.initial_position);
    auto document = outcome_json(outcome);
    if (!scene.hold.is_null()) document["hold"] = scene.hold;  // render.py draws the threads
    std::ofstream(o.out_dir + "/outcome.json") << document.dump(2) << "\n";
    draw_figure("render.py", {o.out_dir, "--title", o.title.empty() ? o.scene.shape : o.title});
    if (!o.quiet)
        std::cout << "render: " << o.scene.shape << " jumped " << outcome.apex_height_m * 1e3
                  << " mm; wrote strip.png, jump.gif, force.png, energies.png, shape.png and the "
                     "recording into " << o.out_dir << "\n";
    return 0;
}

}  // namespace ringjump::commands
