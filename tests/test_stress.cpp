#include <gtest/gtest.h>
#include <omp.h>

#include <map>

#include <ringjump/sim/scenes/stress.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

// The short version of `ringjump bench --stress`: random shapes, particle counts and
// constants far from the paper's; every run ends with a finite outcome or a reported
// instability, never a NaN, an unreported energy gain or an exception.
TEST(Stress, RandomCasesEndFiniteOrReportTheirInstability) {
    std::mt19937 random(7);
    std::map<StressVerdict, int> verdicts;
    for (int i = 0; i < 30; ++i) {
        const StressCase c = random_stress_case(random, 64, true);  // a third not uniform
        const StressResult r = run_stress_case(c);
        ++verdicts[r.verdict];
        EXPECT_NE(r.verdict, StressVerdict::failed) << c.describe() << ": " << r.message;
    }
    // At half its estimated stable step every case must run to a finite outcome: no case is
    // unstable there, and the generator redraws a shape until it is valid.
    EXPECT_EQ(verdicts[StressVerdict::finite] + verdicts[StressVerdict::finite_lossy], 30);
}

TEST(Stress, AnUndampedRingVibratesForTwoSecondsWithoutEnergyDrift) {
    // Free flight, no damping at all: Verlet's energy error oscillates but does not grow.
    // (Bouncing on an undamped ground does drift slowly; `ringjump bench --stress` reports it.)
    const LongRunDrift drift = undamped_long_run(32, 2.0, 1e-5, false);
    EXPECT_GT(drift.early, 0);  // it is measured: the ring vibrates
    EXPECT_LT(drift.late, 1e-4);
    EXPECT_LT(drift.late, 2 * drift.early);
    EXPECT_LT(drift.whole_step_late, 2 * drift.whole_step_early);
}

TEST(Stress, TheSameScenesGiveBitIdenticalOutcomesOnOneOrTwoThreads) {
    std::mt19937 random(11);
    std::vector<StressCase> cases;
    for (int i = 0; i < 6; ++i) cases.push_back(random_stress_case(random, 32, true));
    auto run_all = [&](int threads) {
        std::vector<Outcome> outcomes(cases.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic)
        for (int i = 0; i < static_cast<int>(cases.size()); ++i)
            outcomes[i] = run_stress_case(cases[i]).outcome;
        return outcomes;
    };
    const std::vector<Outcome> one = run_all(1), two = run_all(2), again = run_all(2);
    for (std::size_t i = 0; i < cases.size(); ++i) {
        EXPECT_EQ(one[i].apex_height_m, two[i].apex_height_m) << cases[i].describe();
        EXPECT_EQ(one[i].steps, two[i].steps);
        EXPECT_EQ(one[i].energy_residual, two[i].energy_residual);
        EXPECT_EQ(two[i].apex_height_m, again[i].apex_height_m);
    }
}

}  // namespace
}  // namespace ringjump
