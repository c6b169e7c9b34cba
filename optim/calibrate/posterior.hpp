// Predictions with uncertainty: samples of a calibration's posterior (a constants file), the
// apex of a scene over them, and the statistics a report gives; reproducible by seed.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump::optim {

// One draw of the model: the constants and the dent widths it gives.
struct ModelSample {
    PhysicalConstants constants;
    std::map<std::string, double> shape_widths;  // by shape name, as SceneRequest takes them
};

// Draws ln p ~ N(ln p_file, covariance_log) `count` times (the file's values for what the
// posterior leaves out; all draws the file's values when it has no posterior). The draws
// depend on the seed alone: a 64-bit Mersenne twister and Box-Muller, nothing
// implementation-defined. InputError for a count below 1 or above kMaxSamples.
constexpr int kMaxSamples = 100000;
std::vector<ModelSample> sample_posterior(const ConstantsFile& file, int count, std::uint64_t seed);

// The linear-interpolation quantile of sorted values (numpy's default): q in [0, 1].
double quantile_of_sorted(const std::vector<double>& sorted, double q);

struct PredictSettings {
    int samples = 200;
    std::uint64_t seed = 1;
    std::optional<double> quantile;  // an extra quantile to report
    RunOptions run;
};

struct Prediction {
    double nominal_m = 0;                  // at the file's own values
    std::vector<double> apex_m;            // per sample, in draw order (failed ones left out)
    int failed = 0;                        // samples whose shape is not valid or run unstable
    std::string first_failure;
    double mean_m = 0, std_m = 0, q05_m = 0, q50_m = 0, q95_m = 0;
    std::optional<double> quantile_m;
};

// The apex of `request` (a shape at a level or energy) at each sample, in parallel over the MPI
// ranks and their threads (batch.hpp; each sample depends on its draw alone: the same numbers
// on any thread or rank count). InputError when the shape cannot be
// built at the file's values; UnstableError when the nominal run or every sample fails.
Prediction predict(const SceneRequest& request, const ConstantsFile& file, const PredictSettings& settings);

}  // namespace ringjump::optim
