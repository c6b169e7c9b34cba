// `ringjump predict`: the apex of a shape over the posterior of a calibration (a constants file
// from `calibrate --save`): mean, standard deviation and quantiles, reproducible by seed.

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

int predict(const PredictOptions& o) {
    if (o.constants.empty()) throw InputError("--constants: give the fit's constants file (calibrate --save)");
    if (o.threads < 0) throw InputError("--threads " + std::to_string(o.threads) + ": must be 0 (all cores) or more");
    if (o.samples < 1 || o.samples > optim::kMaxSamples)
        throw InputError("--samples " + std::to_string(o.samples) + ": must be from 1 to " + std::to_string(optim::kMaxSamples));
    if (o.seed < 0) throw InputError("--seed " + std::to_string(o.seed) + ": must not be negative");
    if (o.quantile && !(*o.quantile >= 0 && *o.quantile <= 1)) throw InputError("--quantile: must be from 0 to 1");
    if (o.dt_s && !(*o.dt_s > 0 && *o.dt_s <= 1e-3)) throw InputError("--dt: must be in (0, 1e-3] s");
    if (o.scene.particles && (*o.scene.particles < 8 || *o.scene.particles > kMaxParticles))
        throw InputError("--particles " + std::to_string(*o.scene.particles) + ": must be from 8 to " +
                         std::to_string(kMaxParticles));
    const ConstantsFile file = read_constants_file(o.constants);
    if (o.threads > 0) omp_set_num_threads(capped_threads(o.threads));
    optim::PredictSettings settings;
    settings.samples = o.samples;
    settings.seed = static_cast<std::uint64_t>(o.seed);
    settings.quantile = o.quantile;
    settings.run.dt_s = o.dt_s;
    const optim::Prediction p = optim::predict(o.scene, file, settings);  // over the MPI ranks
    if (!batch::is_root()) return 0;  // rank 0 reports
    using Json = nlohmann::ordered_json;
    if (o.json) {
        Json j;
        j["made_by"] = "ringjump predict (" + provenance() + ")";
        j["shape"] = o.scene.shape;
        j["level"] = o.scene.level ? Json(*o.scene.level) : Json(nullptr);
        j["energy_J"] = o.scene.energy_J ? Json(*o.scene.energy_J) : Json(nullptr);
        j["constants"] = o.constants;
        j["has_posterior"] = file.posterior.has_value();
        j["samples"] = o.samples;
        j["seed"] = o.seed;
        j["dt_s"] = o.dt_s ? Json(*o.dt_s) : Json(nullptr);  // null: each draw's default step
        j["nominal_m"] = p.nominal_m;
        j["mean_m"] = p.mean_m;
        j["std_m"] = p.std_m;
        j["q05_m"] = p.q05_m;
        j["q50_m"] = p.q50_m;
        j["q95_m"] = p.q95_m;
        if (o.quantile) {
            j["quantile"] = *o.quantile;
            j["quantile_m"] = *p.quantile_m;
        }
        j["failed"] = p.failed;
        j["first_failure"] = p.first_failure.empty() ? Json(nullptr) : Json(p.first_failure);
        j["apex_m"] = p.apex_m;
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    std::printf("shape        %s\nconstants    %s%s\n", o.scene.shape.c_str(), o.constants.c_str(),
                file.posterior ? "" : " (no posterior: every sample is the file's values)");
    std::printf("samples      %d (seed %ld), %d failed%s%s\n", o.samples, o.seed, p.failed,
                p.failed ? ": " : "", p.first_failure.c_str());
    std::printf("nominal      %.1f mm (at the fitted values)\n", p.nominal_m * 1e3);
    std::printf("mean         %.1f mm, standard deviation %.1f mm\n", p.mean_m * 1e3, p.std_m * 1e3);
    std::printf("quantiles    5 %%: %.1f mm, 50 %%: %.1f mm, 95 %%: %.1f mm\n", p.q05_m * 1e3, p.q50_m * 1e3,
                p.q95_m * 1e3);
    if (o.quantile) std::printf("quantile %g  %.1f mm\n", *o.quantile, *p.quantile_m * 1e3);
    return 0;
}

void setup_predict(CLI::App& app) {
    auto o = std::make_shared<PredictOptions>();
    CLI::App* command = app.add_subcommand(
        "predict", "a shape's apex over a fit's posterior: mean, spread and quantiles");
    command->add_option("--shape", o->scene.shape, "oval, cap, cup, peanut, dish or a shape file")
        ->capture_default_str();
    add_scene_options(*command, o->scene);
    command->add_option("--constants", o->constants, "the fit's constants file (calibrate --save)")
        ->required();
    command->add_option("--samples", o->samples, "posterior samples")->capture_default_str();
    command->add_option("--seed", o->seed, "seed of the samples")->check(seed_range())->capture_default_str();
    command->add_option("--quantile", o->quantile, "also report this quantile (0 to 1)");
    command->add_option("--dt", o->dt_s,
                        "time step [s] (default: each draw's own, 1.5e-5 at the paper's constants, less for a nearly undamped or a heavily damped ring)");
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    command->add_flag("--json", o->json, "print the prediction as JSON");
    examples(*command, {"predict --shape dish --level 3 --constants fit.json",
                        "predict --shape best.json --constants fit.json --samples 1000 --quantile 0.1 --json"});
    on_run(*command, [o] { return predict(*o); });
}

}  // namespace ringjump::commands
