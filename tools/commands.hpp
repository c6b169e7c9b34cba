// The subcommands of the ringjump program beyond `simulate`, each a function of its options.
#pragma once

#include <string>

namespace ringjump::commands {

struct ReproduceOptions {
    bool json = false;
    std::string results_dir = "results";  // where reproduction.md and .csv are written
    int threads = 0;                      // 0: OpenMP's default
    double dt_s = 1e-5;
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
    int stress_runs = 300;
    unsigned seed = 1;
    bool json = false;
};
int bench(const BenchOptions& options);

}  // namespace ringjump::commands
