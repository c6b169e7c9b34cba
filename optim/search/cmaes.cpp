// GCC 12 falsely warns -Wmaybe-uninitialized in Eigen 3.4's matrix-vector kernels as the
// eigensolver instantiates them; the pragma must cover the first inclusion of Eigen/Core. (The
// CMake build sees Eigen as a system header anyway; a bare -I does not.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <ringjump/optim/search/cmaes.hpp>

#include <Eigen/Eigenvalues>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace ringjump::optim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxCondition = 1e14;         // of C
constexpr double kStagnationRelative = 1e-12;  // spread of recent generation-best costs, relative

void require(bool condition, const std::string& message) {
    if (!condition) throw std::invalid_argument("cmaes_minimize: " + message);
}

void validate(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
              const Eigen::VectorXd& start, const CmaesSettings& settings) {
    require(start.size() > 0, "no parameters");
    require(lower.size() == start.size() && upper.size() == start.size(),
            "lower, upper and start must have the same size");
    require(lower.allFinite() && upper.allFinite(), "bounds must be finite");
    require((lower.array() < upper.array()).all(), "every lower bound must be below its upper");
    // Written so that a NaN start fails too.
    require((start.array() >= lower.array() && start.array() <= upper.array()).all(),
            "start must lie inside the bounds");
    require(settings.population == 0 || settings.population >= 2,
            "population must be 0 (default) or at least 2");
    require(std::isfinite(settings.initial_step) && settings.initial_step > 0,
            "initial_step must be positive");
    require(settings.max_evaluations >= 1, "max_evaluations must be at least 1");
    require(!settings.stop_cost || !std::isnan(*settings.stop_cost), "stop_cost is NaN");
    require(settings.tolerance_x >= 0, "tolerance_x must be non-negative");
    require(std::isfinite(settings.bound_penalty) && settings.bound_penalty >= 0,
            "bound_penalty must be finite and non-negative");
}

// Strategy parameters: the defaults of Hansen's tutorial (table 1) and purecmaes.m.
struct Strategy {
    int lambda;          // population
    int mu;              // parents, the best half
    Eigen::VectorXd w;   // recombination weights, positive, decreasing, summing to 1
    double mueff;        // variance-effective selection mass, 1 / sum w^2
    double cc, cs;       // learning rates of the paths p_c and p_sigma
    double c1, cmu;      // learning rates of the rank-one and rank-mu updates of C
    double damps;        // damping of the step-size change
    double chiN;         // E||N(0, I)||
};

Strategy default_strategy(int n, int population) {
    const double N = n;
    Strategy s;
    s.lambda = population > 0 ? population : 4 + static_cast<int>(std::floor(3 * std::log(N)));
    s.mu = s.lambda / 2;
    s.w.resize(s.mu);
    for (int i = 0; i < s.mu; ++i) s.w[i] = std::log((s.lambda + 1) / 2.0) - std::log(i + 1.0);
    s.w /= s.w.sum();
    s.mueff = 1 / s.w.squaredNorm();
    s.cc = (4 + s.mueff / N) / (N + 4 + 2 * s.mueff / N);
    s.cs = (s.mueff + 2) / (N + s.mueff + 5);
    s.c1 = 2 / ((N + 1.3) * (N + 1.3) + s.mueff);
    s.cmu = std::min(1 - s.c1, 2 * (s.mueff - 2 + 1 / s.mueff) / ((N + 2) * (N + 2) + s.mueff));
    s.damps = 1 + 2 * std::max(0.0, std::sqrt((s.mueff - 1) / (N + 1)) - 1) + s.cs;
    s.chiN = std::sqrt(N) * (1 - 1 / (4 * N) + 1 / (21 * N * N));
    return s;
}

// Whether the last `window` generation-best costs span no more than the relative threshold
// (Hansen's TolHistFun).
bool stagnated(const std::vector<double>& generation_best, int window) {
    if (static_cast<int>(generation_best.size()) < window) return false;
    const auto [lo, hi] =
        std::minmax_element(generation_best.end() - window, generation_best.end());
    return *lo == *hi || *hi - *lo <= kStagnationRelative * std::abs(*lo);
}

}  // namespace

// A numerical kernel, kept whole: one CMA-ES generation (sample, rank, update the mean, the
// paths, the covariance and the step size) reads as the algorithm's published update.
CmaesResult cmaes_minimize(const BatchCost& cost, const Eigen::VectorXd& lower,
                           const Eigen::VectorXd& upper, const Eigen::VectorXd& start,
                           const CmaesSettings& settings) {
    validate(lower, upper, start, settings);
    const int n = static_cast<int>(start.size());
    const Strategy s = default_strategy(n, settings.population);
    const Eigen::VectorXd range = upper - lower;
    // The clamp guards against lower + 1 * range rounding past upper.
    const auto to_bounds = [&](const Eigen::VectorXd& y_clipped) -> Eigen::VectorXd {
        return (lower + y_clipped.cwiseProduct(range)).cwiseMax(lower).cwiseMin(upper);
    };

    // The search distribution N(m, sigma^2 C) in the unit box, C = B diag(D)^2 B^T.
    Eigen::VectorXd m = (start - lower).cwiseQuotient(range);
    double sigma = settings.initial_step;
    Eigen::MatrixXd C = Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd B = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd D = Eigen::VectorXd::Ones(n);
    Eigen::VectorXd pc = Eigen::VectorXd::Zero(n);  // evolution path of C
    Eigen::VectorXd ps = Eigen::VectorXd::Zero(n);  // conjugate evolution path of sigma
    long eigen_evaluations = 0;                     // evaluations at the last eigendecomposition

    std::mt19937_64 rng(settings.seed);
    std::normal_distribution<double> normal;

    CmaesResult result;
    result.best_point = start;
    const auto stop = [&](const char* reason) {
        result.stop_reason = reason;
        return result;
    };
    // Stagnation is judged on the ranked cost, the one the search minimises (while the mean is
    // outside the box only the penalty can improve), and on each generation's best, not the best
    // so far: a lucky early sample would otherwise stop a search that is still converging.
    std::vector<double> generation_best;  // lowest ranked cost of each full generation
    const int stagnation_generations = 10 + static_cast<int>(std::ceil(30.0 * n / s.lambda));

    std::vector<Eigen::VectorXd> y(s.lambda);  // samples in the unit box, unprojected
    std::vector<Eigen::VectorXd> x;            // what the cost sees: y projected into the bounds
    std::vector<double> penalty(s.lambda);      // bound_penalty * ||y - clip(y)||^2
    std::vector<double> ranked_cost(s.lambda);  // cost plus penalty
    std::vector<int> order(s.lambda);
    Eigen::VectorXd z(n);
    Eigen::MatrixXd steps(n, s.mu);  // the mu best (y - m_old) / sigma
    while (true) {
        const int count = static_cast<int>(
            std::min<long>(s.lambda, settings.max_evaluations - result.evaluations));
        x.resize(count);
        for (int k = 0; k < count; ++k) {
            for (int i = 0; i < n; ++i) z[i] = normal(rng);
            y[k] = m + sigma * (B * D.cwiseProduct(z));
            const Eigen::VectorXd clipped = y[k].cwiseMax(0.0).cwiseMin(1.0);
            x[k] = to_bounds(clipped);
            penalty[k] = settings.bound_penalty * (y[k] - clipped).squaredNorm();
        }
        const std::vector<double> f = cost(x);
        if (f.size() != x.size()) {
            throw std::runtime_error("cmaes_minimize: the cost returned " +
                                     std::to_string(f.size()) + " values for " +
                                     std::to_string(x.size()) + " points");
        }
        result.evaluations += count;
        ++result.generations;
        for (int k = 0; k < count; ++k) {
            const double fk = std::isfinite(f[k]) ? f[k] : kInf;  // NaN ranks worst, not random
            if (fk < result.best_cost) {
                result.best_cost = fk;
                result.best_point = x[k];
            }
            ranked_cost[k] = fk + penalty[k];
        }
        if (settings.stop_cost && result.best_cost <= *settings.stop_cost) return stop("stop cost");
        if (count < s.lambda) return stop("evaluations");  // no update from a partial generation

        // Selection and recombination.
        std::iota(order.begin(), order.end(), 0);
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return ranked_cost[a] < ranked_cost[b]; });
        generation_best.push_back(ranked_cost[order[0]]);
        const Eigen::VectorXd m_old = m;
        m.setZero();
        for (int i = 0; i < s.mu; ++i) m += s.w[i] * y[order[i]];
        const Eigen::VectorXd step = (m - m_old) / sigma;

        // Cumulation: p_sigma uses C^-1/2 step = B D^-1 B^T step.
        ps = (1 - s.cs) * ps + std::sqrt(s.cs * (2 - s.cs) * s.mueff) *
                                   (B * (B.transpose() * step).cwiseQuotient(D));
        // h_sigma stalls the rank-one update while |p_sigma| is large (sigma is still growing);
        // E|p_sigma| under random selection, corrected for the path's start at zero.
        const double ps_expected =
            s.chiN * std::sqrt(1 - std::pow(1 - s.cs, 2.0 * result.generations));
        const bool hsig = ps.norm() / ps_expected < 1.4 + 2.0 / (n + 1);
        pc = (1 - s.cc) * pc + (hsig ? std::sqrt(s.cc * (2 - s.cc) * s.mueff) : 0.0) * step;

        // Covariance: rank-one update from p_c, rank-mu update from the selected steps.
        for (int i = 0; i < s.mu; ++i) steps.col(i) = (y[order[i]] - m_old) / sigma;
        const double lost_variance = hsig ? 0.0 : s.cc * (2 - s.cc);  // makes up for hsig = 0
        C = (1 - s.c1 - s.cmu) * C + s.c1 * (pc * pc.transpose() + lost_variance * C) +
            s.cmu * steps * s.w.asDiagonal() * steps.transpose();

        // Cumulative step-size adaptation: |p_sigma| against its length under random selection.
        sigma *= std::exp(s.cs / s.damps * (ps.norm() / s.chiN - 1));
        // Flat fitness (e.g. every point infinite): widen the search, as purecmaes does.
        const int seventy_percent = static_cast<int>(std::ceil(0.7 * s.lambda)) - 1;
        if (ranked_cost[order[0]] == ranked_cost[order[seventy_percent]])
            sigma *= std::exp(0.2 + s.cs / s.damps);

        if (result.evaluations >= settings.max_evaluations) return stop("evaluations");
        // Decompose C only every 1 / (10 n (c1 + cmu)) generations (purecmaes): O(n^3) work kept
        // to O(n^2) per sample, while B and D lag C by less than it changes.
        if (result.evaluations - eigen_evaluations > s.lambda / (s.c1 + s.cmu) / n / 10) {
            eigen_evaluations = result.evaluations;
            C = Eigen::MatrixXd(C.selfadjointView<Eigen::Lower>());  // exactly symmetric
            const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(C);
            const Eigen::VectorXd& d2 = eigen.eigenvalues();  // ascending
            if (eigen.info() != Eigen::Success || !(d2[0] > 0) || d2[n - 1] > kMaxCondition * d2[0])
                return stop("condition");
            B = eigen.eigenvectors();
            D = d2.cwiseSqrt();
        }
        if (sigma * std::sqrt(C.diagonal().maxCoeff()) < settings.tolerance_x)
            return stop("tolerance x");
        if (stagnated(generation_best, stagnation_generations)) return stop("stagnation");
    }
}

}  // namespace ringjump::optim
