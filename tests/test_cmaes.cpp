#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include <ringjump/optim/search/cmaes.hpp>

using ringjump::optim::BatchCost;
using ringjump::optim::cmaes_minimize;
using ringjump::optim::CmaesResult;
using ringjump::optim::CmaesSettings;
using Eigen::VectorXd;

namespace {

// Wraps a pointwise cost as a BatchCost that remembers every point it was asked for.
struct Recorder {
    std::function<double(const VectorXd&)> f;
    std::vector<VectorXd> seen;
    std::vector<long> batch_sizes;

    BatchCost batch() {
        return [this](const std::vector<VectorXd>& points) {
            batch_sizes.push_back(static_cast<long>(points.size()));
            std::vector<double> costs;
            for (const VectorXd& x : points) {
                seen.push_back(x);
                costs.push_back(f(x));
            }
            return costs;
        };
    }
    [[nodiscard]] bool all_inside(const VectorXd& lower, const VectorXd& upper) const {
        for (const VectorXd& x : seen) {
            if ((x.array() < lower.array()).any() || (x.array() > upper.array()).any()) {
                return false;
            }
        }
        return true;
    }
};

double sphere(const VectorXd& x) { return x.squaredNorm(); }

double rosenbrock(const VectorXd& x) {
    double sum = 0;
    for (int i = 0; i + 1 < x.size(); ++i) {
        sum += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
    }
    return sum;
}

VectorXd constant(int n, double value) { return VectorXd::Constant(n, value); }

}  // namespace

// Typically ~2500 evaluations, ending on "tolerance x" at f ~ 1e-16.
TEST(Cmaes, SphereInTenDimensions) {
    Recorder recorder{sphere, {}, {}};
    CmaesSettings settings;
    settings.max_evaluations = 5000;
    const CmaesResult result = cmaes_minimize(recorder.batch(), constant(10, -5), constant(10, 5),
                                              VectorXd::LinSpaced(10, -4, 4), settings);
    EXPECT_LT(result.best_cost, 1e-10);
    EXPECT_EQ(result.stop_reason, "tolerance x");
    EXPECT_LE(result.evaluations, 5000);
    EXPECT_EQ(result.evaluations, static_cast<long>(recorder.seen.size()));
    EXPECT_EQ(result.best_cost, sphere(result.best_point));
}

// Default CMA-ES ends in the local minimum near (-1, 1, ..., 1), f = 3.97, in some 6% of runs
// on 6-D Rosenbrock (from 0: 471 of seeds 1..500; the rest reach (1, ..., 1) in at most 5787
// evaluations, ~3700 on average). So: every run ends in one of the two, and the best of three
// independent runs is the global one (the usual remedy is restarts).
TEST(Cmaes, RosenbrockInSixDimensions) {
    CmaesResult best;
    for (const std::uint64_t seed : {1, 2, 3}) {
        Recorder recorder{rosenbrock, {}, {}};
        CmaesSettings settings;
        settings.max_evaluations = 20000;
        settings.seed = seed;
        const CmaesResult result = cmaes_minimize(recorder.batch(), constant(6, -2),
                                                  constant(6, 2), VectorXd::Zero(6), settings);
        EXPECT_LE(result.evaluations, 20000);
        const bool global = result.best_cost < 1e-12;
        EXPECT_TRUE(global || std::abs(result.best_cost - 3.97394) < 1e-5) << result.best_cost;
        if (result.best_cost < best.best_cost) best = result;
    }
    EXPECT_LT((best.best_point - VectorXd::Ones(6)).lpNorm<Eigen::Infinity>(), 1e-6);
}

// Every coordinate wants x = 3 beyond the upper bound 2.
TEST(Cmaes, MinimumOnTheBoundary) {
    const VectorXd lower = constant(5, -1), upper = constant(5, 2);
    Recorder recorder{[](const VectorXd& x) { return (x.array() - 3).square().sum(); }, {}, {}};
    CmaesSettings settings;
    settings.max_evaluations = 20000;
    const CmaesResult result =
        cmaes_minimize(recorder.batch(), lower, upper, VectorXd::Zero(5), settings);
    EXPECT_LT((result.best_point - upper).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_NEAR(result.best_cost, 5.0, 1e-10);
    EXPECT_TRUE(recorder.all_inside(lower, upper));
    EXPECT_FALSE(recorder.seen.empty());
}

// Two coordinates pushed onto a bound by a constant slope, two with an interior minimum; the
// minimum cost is 0, so the interior coordinates converge to tolerance x.
TEST(Cmaes, ActiveAndInactiveBounds) {
    const VectorXd lower = constant(4, -1), upper = constant(4, 2);
    Recorder recorder{[](const VectorXd& x) {
                          return (2 - x[0]) + (x[2] + 1) + std::pow(x[1] - 0.5, 2) +
                                 std::pow(x[3] - 1, 2);
                      },
                      {},
                      {}};
    CmaesSettings settings;
    settings.max_evaluations = 20000;
    const CmaesResult result =
        cmaes_minimize(recorder.batch(), lower, upper, VectorXd::Zero(4), settings);
    const VectorXd expected = (VectorXd(4) << 2, 0.5, -1, 1).finished();
    EXPECT_LT((result.best_point - expected).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_TRUE(recorder.all_inside(lower, upper));
}

// lambda = 10 in 10-D: 103 evaluations are 10 full generations and one of 3.
TEST(Cmaes, NeverExceedsMaxEvaluations) {
    for (const long max_evaluations : {1L, 100L, 103L}) {
        Recorder recorder{sphere, {}, {}};
        CmaesSettings settings;
        settings.max_evaluations = max_evaluations;
        const CmaesResult result = cmaes_minimize(recorder.batch(), constant(10, -5),
                                                  constant(10, 5), constant(10, 3), settings);
        EXPECT_EQ(static_cast<long>(recorder.seen.size()), max_evaluations);
        EXPECT_EQ(result.evaluations, max_evaluations);
        EXPECT_EQ(result.generations, static_cast<int>(recorder.batch_sizes.size()));
        EXPECT_EQ(recorder.batch_sizes.back(), max_evaluations % 10 ? max_evaluations % 10 : 10);
        EXPECT_EQ(result.stop_reason, "evaluations");
    }
}

TEST(Cmaes, StopCostStopsEarly) {
    const auto run = [](std::optional<double> stop_cost, Recorder& recorder) {
        CmaesSettings settings;
        settings.max_evaluations = 5000;
        settings.stop_cost = stop_cost;
        return cmaes_minimize(recorder.batch(), constant(10, -5), constant(10, 5),
                              VectorXd::LinSpaced(10, -4, 4), settings);
    };
    Recorder stopped{sphere, {}, {}}, full{sphere, {}, {}};
    const CmaesResult result = run(1e-3, stopped);
    run(std::nullopt, full);
    EXPECT_EQ(result.stop_reason, "stop cost");
    EXPECT_LE(result.best_cost, 1e-3);
    // The same search cut short: a prefix of the full run, ending with the first generation that
    // holds a cost <= 1e-3.
    ASSERT_LT(stopped.seen.size(), full.seen.size());
    for (std::size_t k = 0; k < stopped.seen.size(); ++k) {
        ASSERT_TRUE(stopped.seen[k] == full.seen[k]) << "point " << k;
    }
    const long before_last = result.evaluations - stopped.batch_sizes.back();
    for (long k = 0; k < before_last; ++k) EXPECT_GT(sphere(stopped.seen[k]), 1e-3);
}

TEST(Cmaes, SameSeedIsBitwiseIdenticalAndOtherSeedsDiffer) {
    const auto run = [](std::uint64_t seed, Recorder& recorder) {
        CmaesSettings settings;
        settings.max_evaluations = 3000;
        settings.seed = seed;
        return cmaes_minimize(recorder.batch(), constant(6, -2), constant(6, 2),
                              VectorXd::Zero(6), settings);
    };
    Recorder first{rosenbrock, {}, {}}, second{rosenbrock, {}, {}}, other{rosenbrock, {}, {}};
    const CmaesResult a = run(7, first), b = run(7, second), c = run(8, other);
    ASSERT_EQ(first.seen.size(), second.seen.size());
    for (std::size_t k = 0; k < first.seen.size(); ++k) {
        ASSERT_TRUE(first.seen[k] == second.seen[k]) << "point " << k;  // exact equality
    }
    EXPECT_TRUE(a.best_point == b.best_point);
    EXPECT_EQ(a.best_cost, b.best_cost);
    EXPECT_EQ(a.evaluations, b.evaluations);
    EXPECT_EQ(a.generations, b.generations);
    EXPECT_EQ(a.stop_reason, b.stop_reason);

    EXPECT_FALSE(first.seen.front() == other.seen.front());
    EXPECT_FALSE(a.best_point == c.best_point);
}

// Half the box returns NaN or inf; the search ranks those last and finds the minimum in the rest.
TEST(Cmaes, NonFiniteCostsRankLast) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    Recorder recorder{[&](const VectorXd& x) {
                          if (x[0] < 0) return x[1] < 0 ? nan : inf;
                          return (x.array() - 0.5).square().sum();
                      },
                      {},
                      {}};
    CmaesSettings settings;
    settings.max_evaluations = 5000;
    const CmaesResult result = cmaes_minimize(recorder.batch(), constant(3, -1), constant(3, 1),
                                              constant(3, -0.5), settings);
    EXPECT_LT((result.best_point - constant(3, 0.5)).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_TRUE(std::isfinite(result.best_cost));
}

// Curvatures 1 and 1e16: C has to learn a condition number of 1e16, so with tolerance x off the
// search ends on the limit of 1e14 (within 1400 evaluations on seeds 1..300).
TEST(Cmaes, IllConditionedStopsOnCondition) {
    Recorder recorder{[](const VectorXd& x) { return x[0] * x[0] + 1e16 * x[1] * x[1]; }, {}, {}};
    CmaesSettings settings;
    settings.max_evaluations = 20000;
    settings.tolerance_x = 0;
    const CmaesResult result = cmaes_minimize(recorder.batch(), constant(2, -1), constant(2, 2),
                                              constant(2, 0.5), settings);
    EXPECT_EQ(result.stop_reason, "condition");
    EXPECT_LT(result.evaluations, 20000);
}

TEST(Cmaes, CostErrorsPropagate) {
    const VectorXd lower = constant(2, 0), upper = constant(2, 1), start = constant(2, 0.5);
    const BatchCost throwing = [](const std::vector<VectorXd>&) -> std::vector<double> {
        throw std::domain_error("simulation failed");
    };
    EXPECT_THROW(cmaes_minimize(throwing, lower, upper, start, {}), std::domain_error);
    const BatchCost short_batch = [](const std::vector<VectorXd>& points) {
        return std::vector<double>(points.size() - 1, 0.0);
    };
    EXPECT_THROW(cmaes_minimize(short_batch, lower, upper, start, {}), std::runtime_error);
}

TEST(Cmaes, BadInputsThrow) {
    const BatchCost cost = [](const std::vector<VectorXd>& points) {
        return std::vector<double>(points.size(), 0.0);
    };
    const VectorXd lower = constant(2, 0), upper = constant(2, 1), start = constant(2, 0.5);
    const auto bad = [&](const VectorXd& lo, const VectorXd& up, const VectorXd& x0,
                         const CmaesSettings& settings) {
        EXPECT_THROW(cmaes_minimize(cost, lo, up, x0, settings), std::invalid_argument);
    };
    bad(lower, upper, constant(2, 1.5), {});                                   // start outside
    bad(lower, upper, constant(2, std::numeric_limits<double>::quiet_NaN()), {});  // NaN start
    bad(upper, lower, start, {});                                              // lower > upper
    bad(lower, lower, start, {});                                              // lower == upper
    bad(lower, upper, constant(3, 0.5), {});                                   // sizes differ
    bad(lower, constant(3, 1), start, {});
    bad(VectorXd(), VectorXd(), VectorXd(), {});                               // no parameters
    bad(lower, constant(2, std::numeric_limits<double>::infinity()), start, {});
    const auto with = [](auto change) {
        CmaesSettings settings;
        change(settings);
        return settings;
    };
    bad(lower, upper, start, with([](CmaesSettings& s) { s.population = 1; }));
    bad(lower, upper, start, with([](CmaesSettings& s) { s.population = -4; }));
    bad(lower, upper, start, with([](CmaesSettings& s) { s.initial_step = 0; }));
    bad(lower, upper, start, with([](CmaesSettings& s) { s.max_evaluations = 0; }));
    bad(lower, upper, start, with([](CmaesSettings& s) { s.tolerance_x = -1; }));
    bad(lower, upper, start, with([](CmaesSettings& s) { s.bound_penalty = -1; }));
    bad(lower, upper, start,
        with([](CmaesSettings& s) { s.stop_cost = std::numeric_limits<double>::quiet_NaN(); }));
    EXPECT_NO_THROW(cmaes_minimize(cost, lower, upper, lower, {}));  // start on a bound is fine
}
