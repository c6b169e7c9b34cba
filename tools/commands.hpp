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
