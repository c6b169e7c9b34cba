// The subcommands of the ringjump program: each one's setup, and those beyond `simulate` as functions.
#pragma once

#include <cstdint>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace CLI {
class App;
}

namespace ringjump::commands {

// Each adds its subcommand to the program (ringjump.cpp): the options, the help's examples, and
// the callback that runs the command and keeps its exit code (options.hpp, on_run).
void setup_simulate(CLI::App& app);
void setup_reproduce(CLI::App& app);
void setup_fit_presets(CLI::App& app);
void setup_bench(CLI::App& app);
void setup_optimize(CLI::App& app);
void setup_calibrate(CLI::App& app);
void setup_render(CLI::App& app);
void setup_fit_threads(CLI::App& app);
void setup_sensitivity(CLI::App& app);
void setup_predict(CLI::App& app);
void setup_merge(CLI::App& app);
void setup_constants(CLI::App& app);

// A resampled outline's notes (turned round, scaled: the scene's `resample`), said on stderr.
inline void say_resample_notes(const Scene& scene) {
    if (!scene.resample) return;
    for (const std::string& note : scene.resample->notes) std::cerr << "ringjump: note: " << note << "\n";
}

// The constants a command runs on: the paper's, under a constants file's (--constants FILE, from
// `calibrate --save` or written by hand), under the ring of the command's problem file, under
// the ring of the command line (--ring, --diameter, ...), under explicit flags (by constant name).
struct ConstantsChoice {
    std::string file;
    std::map<std::string, double> flags;
    RingDescription ring;           // the command line's
    RingDescription problem_ring;   // the problem file's "ring" section, set by the command

    // The constants and the file's fitted widths (choose_constants): InputError for a bad file.
    [[nodiscard]] ChosenConstants choose() const {
        return choose_constants(file, flags, problem_ring, ring);
    }
    // "the paper's constants" or "the constants of FILE", and the flags, for a report.
    [[nodiscard]] std::string describe() const;
};

struct ReproduceOptions {
    bool json = false;
    std::string results_dir = "results";  // where reproduction.md and .csv are written
    int threads = 0;                      // 0: OpenMP's default
    std::optional<double> dt_s;  // none: the model's default_time_step (sim/step/step_policy.hpp)
    ConstantsChoice constants;
    // A fit's constants file (calibrate --save): each scene's band over `samples` draws of its
    // posterior, beside the measured height; the table above stays at `constants`.
    std::string bands;
    int samples = 200;
    long seed = 1;
};
int reproduce(const ReproduceOptions& options);

struct FitPresetsOptions {
    std::string problems_dir = "problems";  // the presets' files, rewritten in place
    int threads = 0;
};
int fit_presets(const FitPresetsOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

struct BenchOptions {
    std::string scenes;                   // "cap:3,dish:1"; empty: the paper's 12
    std::string results_dir = "results";
    bool quick = false;                   // a few settings only (a smoke test of the study)
    bool stress = false;                  // the stability stress suite instead
    bool self_contact_cost = false;       // the scenes with and without self-contact, timed
    int stress_runs = 300;
    unsigned seed = 1;
    bool json = false;
    // A ringjump program of an earlier commit, timed on the same scenes in the same run.
    std::string baseline;
    ConstantsChoice constants;            // the scenes' (the study's reference included)
};
int bench(const BenchOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

// Runs the figure script tools/SCRIPT with these arguments; std::runtime_error if it fails.
void draw_figure(const std::string& script, const std::vector<std::string>& arguments);

struct OptimizeOptions {
    std::string problem = "optimize-level3";  // embedded name or file
    std::optional<std::string> objective;     // overrides the problem's
    std::optional<double> min_height_m;       // the distance objective's height to reach
    std::optional<std::string> global, local;
    std::optional<long> evaluations;
    std::optional<int> starts;
    std::optional<long> seed;
    std::optional<double> time_limit_s, target;
    int threads = 0;
    std::string checkpoint;   // resume from and save to this file
    std::string out;          // write the optimum as a shape problem file
    std::string trace;        // write every evaluation (CSV)
    bool json = false;
    bool quiet = false;       // no progress bar
    long interrupt_after = -1;  // testing: stop as if interrupted
    ConstantsChoice constants;
};
int optimize(const OptimizeOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

struct CalibrateOptions {
    std::string data;        // CSV of measurements; empty: the paper's Table I
    std::string parameters;  // comma-separated; empty: the default set
    std::string priors;      // NAME=WIDTH,...: Gaussian priors on ln NAME about the start value
    std::string loss = "none";
    double relative_step = 0.05;
    int max_iterations = 40;
    int particles = 64;
    std::optional<double> dt_s;  // none: each model's default_time_step
    int threads = 0;
    bool no_cv = false;
    bool json = false;
    bool quiet = false;
    std::string results_dir;  // write calibration.md/.json here (with the step scan)
    std::string save;         // write the fit as a constants file (--constants elsewhere)
    RingDescription ring;     // the ring the measurements were made on (--ring, --diameter, ...)
};
int calibrate(const CalibrateOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

struct RenderOptions {
    SceneRequest scene;
    std::string out_dir = "render";
    std::string title;         // default: the shape's name
    std::optional<double> dt_s;  // none: the model's default_time_step (sim/step/step_policy.hpp)
    int record_every = 20;
    bool quiet = false;
    bool no_self_contact = false;  // the strip may pass through itself
    ConstantsChoice constants;
};
int render(const RenderOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

struct SensitivityOptions {
    std::string study;               // a study file or an embedded study-* name
    std::string shard;               // "I/N": run part I of N and write it; empty: everything
    std::string export_design;       // write the design (SALib's layout) to this file, run nothing
    std::string results_dir = "results";
    int threads = 0;
    bool json = false;
    bool quiet = false;
    ConstantsChoice constants;        // the nominal point of the study
};
int sensitivity(const SensitivityOptions& options);

struct MergeOptions {
    std::vector<std::string> files;  // the shards of one study
    std::string results_dir = "results";
    bool json = false;
};
int merge(const MergeOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

// `ringjump fit-threads`: the thread layout nearest a shape (threads.hpp, fit_threads).
struct FitThreadsOptions {
    SceneRequest scene;
    int count = 3;            // threads
    std::vector<std::string> start;  // layouts "u:ratio,u:ratio,...", tried first
    int starts = 8;           // starts in all: the given, then symmetric, then random ones
    std::uint64_t seed = 1;   // of the random starts
    int threads = 0;          // OpenMP threads over the starts (0: the default)
    int iterations = 30;      // Levenberg-Marquardt iterations per start
    std::optional<double> dt_s;  // none: the model's default_time_step (sim/step/step_policy.hpp)
    bool full = false;
    std::string out;          // write the layout as a shape file
    bool json = false;
    ConstantsChoice constants;  // the model and the ring (the shape file's under the flags')
};
int fit_threads(const FitThreadsOptions& options);

}  // namespace ringjump::commands

namespace ringjump::commands {

// `ringjump predict`: a shape's apex over a fit's posterior (optim/calibrate/posterior.hpp).
struct PredictOptions {
    SceneRequest scene;
    std::string constants;        // the constants file (its posterior); required
    int samples = 200;
    long seed = 1;
    std::optional<double> quantile;
    std::optional<double> dt_s;  // none: each model's default_time_step
    int threads = 0;
    bool json = false;
};
int predict(const PredictOptions& options);

}  // namespace ringjump::commands
