#include <ringjump/optim/calibrate/posterior.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/scene.hpp>

namespace ringjump::optim {

namespace {

// Standard normal draws from the twister's bits alone (std::normal_distribution is
// implementation-defined: another standard library would draw other numbers).
class Normal {
public:
    explicit Normal(std::uint64_t seed) : bits_(seed) {}
    double operator()() {
        if (spare_) {
            const double z = *spare_;
            spare_.reset();
            return z;
        }
        const double u1 = uniform_open(), u2 = uniform_open();
        const double r = std::sqrt(-2 * std::log(u1));
        spare_ = r * std::sin(2 * kPi * u2);
        return r * std::cos(2 * kPi * u2);
    }

private:
    double uniform_open() {  // in (0, 1): 53 random bits, never 0
        return (static_cast<double>(bits_() >> 11) + 0.5) * 0x1.0p-53;
    }
    std::mt19937_64 bits_;
    std::optional<double> spare_;
};

// One sample's apex, or why it has none; as bytes between MPI ranks (batch.hpp).
struct Draw {
    std::optional<double> apex_m;
    std::string failure;
};
void put(batch::Writer& w, const Draw& d) {
    batch::put(w, d.apex_m);
    batch::put(w, d.failure);
}
void get(batch::Reader& r, Draw& d) {
    batch::get(r, d.apex_m);
    batch::get(r, d.failure);
}

}  // namespace

std::vector<ModelSample> sample_posterior(const ConstantsFile& file, int count, std::uint64_t seed) {
    if (count < 1 || count > kMaxSamples)
        throw InputError("samples: " + std::to_string(count) + " must be from 1 to " + std::to_string(kMaxSamples));
    const ModelSample nominal{apply_constants(file), file.shape_widths};
    std::vector<ModelSample> samples(static_cast<std::size_t>(count), nominal);
    if (!file.posterior) return samples;
    const Posterior& p = *file.posterior;
    const auto n = static_cast<Eigen::Index>(p.parameters.size());
    // covariance = V diag(lambda) V^T: ln p = mean + V sqrt(lambda) z, which holds for a
    // semi-definite covariance (a direction the fit did not determine has lambda = 0).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(p.covariance_log);
    const Eigen::MatrixXd root =
        eigen.eigenvectors() * eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    Eigen::VectorXd mean(n);
    for (Eigen::Index k = 0; k < n; ++k) mean(k) = std::log(file_value(file, p.parameters[static_cast<std::size_t>(k)]));
    Normal normal(seed);
    for (ModelSample& sample : samples) {
        Eigen::VectorXd z(n);
        for (Eigen::Index k = 0; k < n; ++k) z(k) = normal();
        const Eigen::VectorXd log_value = mean + root * z;
        for (Eigen::Index k = 0; k < n; ++k) {
            const std::string& name = p.parameters[static_cast<std::size_t>(k)];
            const double value = std::exp(log_value(k));
            if (const auto [shape, is_width] = width_parameter(name); is_width) sample.shape_widths[shape] = value;
            else set_constant(sample.constants, name, value);
        }
    }
    return samples;
}

double quantile_of_sorted(const std::vector<double>& sorted, double q) {
    if (sorted.empty()) throw InputError("a quantile of no values");
    if (!(q >= 0 && q <= 1)) throw InputError("quantile " + std::to_string(q) + ": must be in [0, 1]");
    const double position = q * static_cast<double>(sorted.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(position));
    const std::size_t above = std::min(below + 1, sorted.size() - 1);
    return sorted[below] + (position - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

Prediction predict(const SceneRequest& request, const ConstantsFile& file, const PredictSettings& settings) {
    if (settings.quantile && !(*settings.quantile >= 0 && *settings.quantile <= 1))
        throw InputError("--quantile: must be from 0 to 1");
    const std::vector<ModelSample> samples = sample_posterior(file, settings.samples, settings.seed);
    Prediction prediction;
    SceneRequest nominal = request;
    nominal.shape_widths = file.shape_widths;
    const Scene nominal_scene = make_scene(nominal, apply_constants(file));
    {
        const Outcome o = simulate(nominal_scene, settings.run);
        if (o.status != RunStatus::ok) throw UnstableError("at the file's own values: " + o.message);
        prediction.nominal_m = o.apex_height_m;
    }
    // Coordinates (a .csv shape, resampled or not) do not depend on the constants a draw varies
    // (the ring's size is not drawn): read and placed once. A shape built from a profile is
    // built again in each draw: its stored energy, at the draw's rigidity, sets its amplitude.
    const bool coordinates = request.shape.size() > 4 &&
                             request.shape.compare(request.shape.size() - 4, 4, ".csv") == 0;
    const std::vector<Draw> draws = batch::run<Draw>(static_cast<int>(samples.size()), [&](int i) {
        Draw d;
        try {
            const ModelSample& sample = samples[static_cast<std::size_t>(i)];
            SceneRequest r = request;
            r.shape_widths = sample.shape_widths;
            const Scene scene =
                coordinates ? Scene{make_model(sample.constants, nominal_scene.model.particles), nominal_scene.initial_position}
                            : make_scene(r, sample.constants);
            const Outcome o = simulate(scene, settings.run);
            if (o.status == RunStatus::ok) d.apex_m = o.apex_height_m;
            else d.failure = "unstable: " + o.message;
        } catch (const std::exception& e) {
            d.failure = e.what();
        }
        return d;
    });
    for (std::size_t i = 0; i < draws.size(); ++i) {
        if (draws[i].apex_m) prediction.apex_m.push_back(*draws[i].apex_m);
        else if (prediction.failed++ == 0) prediction.first_failure = "sample " + std::to_string(i) + ": " + draws[i].failure;
    }
    if (prediction.apex_m.empty())
        throw UnstableError("no sample could be simulated (" + prediction.first_failure + ")");
    const std::vector<double>& h = prediction.apex_m;
    double sum = 0;
    for (double x : h) sum += x;
    prediction.mean_m = sum / static_cast<double>(h.size());
    double squares = 0;
    for (double x : h) squares += (x - prediction.mean_m) * (x - prediction.mean_m);
    prediction.std_m = h.size() > 1 ? std::sqrt(squares / static_cast<double>(h.size() - 1)) : 0.0;
    std::vector<double> sorted = h;
    std::sort(sorted.begin(), sorted.end());
    prediction.q05_m = quantile_of_sorted(sorted, 0.05);
    prediction.q50_m = quantile_of_sorted(sorted, 0.50);
    prediction.q95_m = quantile_of_sorted(sorted, 0.95);
    if (settings.quantile) prediction.quantile_m = quantile_of_sorted(sorted, *settings.quantile);
    return prediction;
}

}  // namespace ringjump::optim
