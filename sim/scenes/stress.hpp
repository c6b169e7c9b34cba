// The stability stress suite's cases: random valid shapes, particle counts and constants far
// from the paper's, each run to an outcome or a reported instability. Shared by
// `ringjump bench --stress` and its short version in the tests.
#pragma once

#include <random>
#include <string>

#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump {

struct StressCase {
    int particles = 64;
    PhysicalConstants constants;
    ShapeSpec shape;
    RunOptions options;
    std::string describe() const;
};

// Draws a case: N in 16..512, k_ground 1e4..1e9, b_ground 0..1e4, mu 0..2, b_bend 0..1e-3
// (at N = 64), a random Fourier profile (modes 2..6) at up to 0.2 J, a stable step; with
// `nonuniform_rings`, one ring in three not uniform (a random segment and payload; the draws
// differ from then on, so a seed's uniform cases are those without). Shapes
// that cannot be built are redrawn at lower energy; `max_particles` caps N.
StressCase random_stress_case(std::mt19937& random, int max_particles = 512, bool nonuniform_rings = false);

enum class StressVerdict {
    finite,          // an outcome with every number finite, no energy gained beyond tolerance
    finite_lossy,    // the same, but the step lost more than the tolerance of energy
                     // numerically (too coarse for these constants: inaccurate, not unstable)
    unstable,        // the simulator reported an instability (a legitimate end)
    invalid_shape,   // no valid shape could be drawn
    failed,          // a NaN in an outcome, energy gained unreported, or an exception
};

struct StressResult {
    StressVerdict verdict = StressVerdict::failed;
    Outcome outcome;
    std::string message;
};

StressResult run_stress_case(const StressCase& c);
const char* verdict_name(StressVerdict verdict);

// An undamped, frictionless ring for `seconds`, vibrating (it starts as an oval holding
// 0.02 J): bouncing on an undamped ground, or in free flight (thrown up so that it lands no
// sooner). The largest imbalance of the energy ledger in the first and in the last tenth of the
// run, as fractions of the total energy (no drift: the two are alike).
struct LongRunDrift {
    double early = 0, late = 0;
    double whole_step_early = 0, whole_step_late = 0;  // kinetic + potential at whole steps
    long steps = 0;
};
LongRunDrift undamped_long_run(int particles, double seconds, double dt, bool bouncing);

}  // namespace ringjump
