#include <ringjump/optim/search/thread_fit.hpp>

#include <ceres/ceres.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

namespace {

// Layout from the fit's parameters: K arc positions (wrapped into [0, 1)), then ln(r_k / r_0).
std::vector<ThreadTie> layout_of(const double* p, int count) {
    std::vector<ThreadTie> ties(count);
    for (int k = 0; k < count; ++k) {
        ties[k].at = p[k] - std::floor(p[k]);
        ties[k].length_ratio = k == 0 ? 1.0 : std::exp(p[count + k - 1]);
    }
    return ties;
}

// A slack thread's residual per metre of slack, against the particles' (whose squares sum to
// the mean squared distance): 10 makes 0.1 mm of slack cost as much as 1 mm of RMS distance,
// so the fit pulls a slack thread taut long before it trades shape for it.
constexpr double kSlackWeight = 10;
// A particle's surface strain above 0.99 of the yield strain costs kStrainWeight times the
// excess (over sqrt N, as the offsets): 100 m makes an excess of 1e-4 (1.5 % of the yield) at one
// particle cost as much as 1.25 mm of RMS distance, so the fit stays within the elastic limit a
// valid shape needs, with a 1 % margin for the soft penalty's last small excess.
constexpr double kStrainWeight = 100;
constexpr double kStrainFraction = 0.99;
// The finite-difference step in the arc positions and ln ratios (both of order one): the
// equilibria are solved to 1e-12 m and 1e-10 of the energy, so the differences' noise is some
// 1e-7 of the Jacobian's entries; their truncation error, of the step's order, only slows
// Gauss-Newton's last steps (the residual's zero is unchanged).
constexpr double kDifferenceStep = 1e-5;

// The fit's residuals at a trial layout: each particle's offset from the target, scaled by
// 1 / sqrt(N) (their squares sum to the mean squared distance), then each thread's slack times
// kSlackWeight, then each particle's surface strain beyond the limit (kStrainWeight). A layout
// that cannot be built (no equilibrium at the energy, a thread across the strip, the knot
// outside) gives no residuals: Ceres then rejects the step and shrinks its trust
// region, and a finite difference that lands there is taken from the other side.
class FitCost final : public ceres::CostFunction {
public:
    FitCost(const Model& model, const Points& target, double energy_J, int count, ThreadFit& fit)
        : model_(model), target_(target), energy_J_(energy_J), count_(count), fit_(fit) {
        set_num_residuals(3 * model.particles + count);
        mutable_parameter_block_sizes()->push_back(2 * count - 1);
    }

    // The residuals at p, or why the layout there cannot be built (empty when it can).
    std::string residuals_at(const std::vector<double>& p, double* r) const {
        if (p == cached_p_) {
            std::copy(cached_r_.begin(), cached_r_.end(), r);
            return cached_error_;
        }
        cached_p_ = p;
        cached_r_.assign(num_residuals(), 0.0);
        cached_error_ = evaluate(p, cached_r_.data());
        std::copy(cached_r_.begin(), cached_r_.end(), r);
        return cached_error_;
    }

    bool Evaluate(double const* const* parameters, double* residuals,
                  double** jacobians) const override {
        const int m = 2 * count_ - 1, rows = num_residuals();
        std::vector<double> p(parameters[0], parameters[0] + m);
        if (!residuals_at(p, residuals).empty()) return false;
        if (!jacobians || !jacobians[0]) return true;
        // Forward differences (each costs a whole equilibrium, so one a parameter, not two),
        // backward where forward cannot be built, a zero column where neither can
        // (Levenberg-Marquardt's damping then keeps that parameter still).
        std::vector<double> moved(rows);
        for (int i = 0; i < m; ++i) {
            std::vector<double> q = p;
            double step = kDifferenceStep;
            q[i] = p[i] + step;
            bool ok = residuals_at(q, moved.data()).empty();
            if (!ok) {
                step = -kDifferenceStep;
                q[i] = p[i] + step;
                ok = residuals_at(q, moved.data()).empty();
            }
            for (int row = 0; row < rows; ++row)
                jacobians[0][row * m + i] = ok ? (moved[row] - residuals[row]) / step : 0.0;
        }
        return true;
    }

private:
    std::string evaluate(const std::vector<double>& p, double* r) const {
        ++fit_.evaluations;
        ThreadHold hold;
        try {
            hold = hold_at_energy(model_, layout_of(p.data(), count_), energy_J_);
        } catch (const InputError& e) {
            ++fit_.failed_evaluations;
            return e.what();
        }
        double violation = 0;
        if (std::string problems = hold_geometry_problems(hold, violation); !problems.empty()) {
            ++fit_.failed_evaluations;
            return problems;
        }
        place_hold_on_ground(hold);
        const int n = model_.particles;
        const double scale = 1.0 / std::sqrt(static_cast<double>(n));
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < 2; ++i) r[2 * j + i] = scale * (hold.position(i, j) - target_(i, j));
        for (int k = 0; k < count_; ++k) {
            const HeldThread& t = hold.threads[k];
            r[2 * n + k] = t.slack ? kSlackWeight * std::max(0.0, t.length_m - t.distance_m) : 0.0;
        }
        // The surface strain as a valid shape reckons it (shapes.cpp): |turning| / l * t / 2.
        const Eigen::VectorXd turning = turning_angles(hold.position);
        const double limit = kStrainFraction * model_.constants.yield_strain;
        for (int j = 0; j < n; ++j) {
            const double strain =
                std::abs(turning(j)) / model_.edge_length_m * 0.5 * model_.constants.strip_thickness_m;
            r[2 * n + count_ + j] = scale * kStrainWeight * std::max(0.0, strain - limit);
        }
        return {};
    }

    const Model& model_;
    const Points& target_;
    double energy_J_;
    int count_;
    ThreadFit& fit_;
    // The last evaluation: Ceres asks for the residuals at an accepted step, then again with
    // the Jacobian there.
    mutable std::vector<double> cached_p_, cached_r_;
    mutable std::string cached_error_;
};

// The hold of `ties` with every slack thread shortened to just taut (1e-6 of its length under
// the distance it spans, some 20 nm: the shape moves by about as much), so a fit that ends
// barely slack gives a layout that can be built; the hold as it was when that fails.
ThreadHold tightened(const Model& model, std::vector<ThreadTie>& ties, double energy_J, ThreadHold hold) {
    std::vector<ThreadTie> shorter = ties;
    bool any = false;
    for (std::size_t k = 0; k < ties.size(); ++k) {
        const HeldThread& t = hold.threads[k];
        if (!t.slack || !(t.length_m > t.distance_m)) continue;
        shorter[k].length_ratio *= t.distance_m / t.length_m * (1 - 1e-6);
        any = true;
    }
    if (!any) return hold;
    try {
        ThreadHold taut = hold_at_energy(model, shorter, energy_J);
        ties = shorter;
        return taut;
    } catch (const InputError&) {
        return hold;
    }
}

}  // namespace

ThreadFit fit_threads(const Model& model, const Points& target, double stored_energy_J,
                      const std::vector<ThreadTie>& start, int max_iterations) {
    if (const std::string problem = validate_threads(start); !problem.empty()) throw InputError(problem);
    if (target.cols() != model.particles) throw InputError("the target shape has another particle count");
    if (max_iterations < 0) throw InputError("fit_threads: the iterations must not be negative");
    const int count = static_cast<int>(start.size());
    Points placed = target;
    placed.row(0).array() -= placed.row(0).mean();
    placed.row(1).array() -= placed.row(1).minCoeff();
    std::vector<double> p(2 * count - 1);
    for (int k = 0; k < count; ++k) p[k] = start[k].at;
    for (int k = 1; k < count; ++k) p[count + k - 1] = std::log(start[k].length_ratio / start[0].length_ratio);
    ThreadFit fit;
    auto* cost = new FitCost(model, placed, stored_energy_J, count, fit);
    {
        std::vector<double> r(cost->num_residuals());
        if (const std::string why = cost->residuals_at(p, r.data()); !why.empty()) {
            delete cost;
            throw InputError("the start layout cannot be held: " + why);
        }
    }
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, p.data());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = max_iterations;
    options.function_tolerance = 1e-10;
    options.parameter_tolerance = 1e-8;
    // A rejected step is cheap next to giving up: near the edge of what can be held several
    // in a row may fail before the trust region is small enough (Ceres' default stops at 5).
    options.max_num_consecutive_invalid_steps = 30;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    fit.iterations = static_cast<int>(summary.iterations.size()) - 1;  // iteration 0 is the start
    fit.termination = summary.message;
    fit.ties = layout_of(p.data(), count);
    ThreadHold hold = hold_at_energy(model, fit.ties, stored_energy_J);
    fit.hold = tightened(model, fit.ties, stored_energy_J, std::move(hold));
    place_hold_on_ground(fit.hold);
    fit.rms_m = std::sqrt((fit.hold.position - placed).colwise().squaredNorm().mean());
    return fit;
}

namespace {

// Uniform in [0, 1) from the generator's raw 64 bits (std::uniform_real_distribution's
// algorithm is the library's choice; this is the same everywhere).
double unit_draw(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }

std::vector<ThreadTie> wrapped_layout(const std::vector<double>& at) {
    std::vector<ThreadTie> ties;
    for (double u : at) ties.push_back({u - std::floor(u), 1.0});
    return ties;
}

}  // namespace

std::vector<std::vector<ThreadTie>> thread_fit_starts(
    int count, int starts, std::uint64_t seed, const std::vector<std::vector<ThreadTie>>& given) {
    if (count < kMinThreads || count > kMaxThreads)
        throw InputError("thread_fit_starts: " + validate_threads(std::vector<ThreadTie>(count)));
    if (starts < 1) throw InputError("a fit needs at least one start, asked for " + std::to_string(starts));
    std::vector<std::vector<ThreadTie>> out;
    for (const auto& ties : given) {
        if (static_cast<int>(ties.size()) != count)
            throw InputError("a start layout has " + std::to_string(ties.size()) + " threads, the fit " +
                             std::to_string(count));
        if (static_cast<int>(out.size()) < starts) out.push_back(ties);
    }
    // Symmetric about the axis through u = c and c + 1/2: K odd, one thread at c and pairs at
    // c +- w i / (m + 1/2); K even, pairs at c +- w (i - 1/2) / m (i = 1..m). w = 1/2 spaces
    // them evenly; smaller w groups them about c.
    const int pairs = count / 2;
    for (double spread : {0.5, 0.3, 0.15})
        for (double centre : {0.0, 0.5}) {
            if (static_cast<int>(out.size()) >= starts) break;
            std::vector<double> at;
            if (count % 2 == 1) at.push_back(centre);
            for (int i = 1; i <= pairs; ++i) {
                const double offset = count % 2 == 1 ? spread * i / (pairs + 0.5) : spread * (i - 0.5) / pairs;
                at.push_back(centre - offset);
                at.push_back(centre + offset);
            }
            out.push_back(wrapped_layout(at));
        }
    std::mt19937_64 random(seed);
    while (static_cast<int>(out.size()) < starts) {
        std::vector<ThreadTie> ties(count);
        for (ThreadTie& t : ties) t.at = unit_draw(random);
        for (ThreadTie& t : ties) t.length_ratio = std::exp(0.6 * unit_draw(random) - 0.3);
        if (validate_threads(ties).empty()) out.push_back(ties);
    }
    return out;
}

ThreadMultiFit fit_threads_from_starts(const Model& model, const Points& target,
                                       double stored_energy_J,
                                       const std::vector<std::vector<ThreadTie>>& starts,
                                       int max_iterations, int threads,
                                       const std::function<std::string(const ThreadFit&)>& acceptable) {
    ThreadMultiFit result;
    const int count = static_cast<int>(starts.size());
    result.starts.resize(count);
    const int workers = threads > 0 ? capped_threads(threads) : omp_get_max_threads();
    // Each start is fitted alone (Ceres on one thread) and written to its own slot: the outcome
    // is the same on any number of threads.
#pragma omp parallel for schedule(dynamic, 1) num_threads(workers)
    for (int i = 0; i < count; ++i) {
        ThreadFitStart& s = result.starts[i];
        s.start = starts[i];
        try {
            s.fit = fit_threads(model, target, stored_energy_J, starts[i], max_iterations);
            s.error = acceptable ? acceptable(s.fit) : std::string();
            s.ok = s.error.empty();
        } catch (const std::exception& e) {
            s.error = e.what();
        }
    }
    for (int i = 0; i < count; ++i)
        if (result.starts[i].ok && (result.best < 0 || result.starts[i].fit.rms_m < result.starts[result.best].fit.rms_m))
            result.best = i;
    return result;
}

}  // namespace ringjump
