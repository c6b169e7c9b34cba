// Thread-held shapes, as the paper builds them: K threads tied to the ring and crossing at one
// free knot; the static equilibrium of the ring (bending, gravity, ground) with its threads.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model.hpp"
#include "points.hpp"

namespace ringjump {

constexpr int kMinThreads = 2;
constexpr int kMaxThreads = 6;

// One thread of a layout: tied at arc position `at` (u = s / L from particle 0, counterclockwise,
// in [0, 1)), its length `length_ratio` times a factor common to all threads (fixed by the
// stored energy) times the ring's radius.
struct ThreadTie {
    double at = 0;
    double length_ratio = 1;
};

// Empty when the layout is usable (2 to 6 threads, at in [0, 1), ratios positive and finite,
// no two ties at the same point); otherwise what is wrong.
std::string validate_threads(const std::vector<ThreadTie>& ties);

// Where a thread is tied: at the point a fraction `fraction` along edge `edge` (from particle
// `edge` to `edge` + 1), u N = edge + fraction, so a tie moves smoothly with u (what an
// optimiser needs); a rigid edge carries the thread's pull as (1 - fraction) and fraction of it
// on its two particles. `particle` is the nearest particle, for a builder.
struct ThreadAttachment {
    int edge = 0;
    double fraction = 0;
    int particle = 0;
};
ThreadAttachment thread_attachment(double at, int particles);
Eigen::Vector2d tie_point(const Points& x, const ThreadAttachment& a);

struct HeldThread {
    double at = 0;
    ThreadAttachment attachment;
    double length_m = 0;    // its length, knot to tie
    double distance_m = 0;  // tie point to knot at equilibrium (= length unless slack)
    double tension_N = 0;   // zero when slack
    bool slack = false;
};

// A static equilibrium of the ring held by its threads, resting on the ground under gravity.
struct ThreadHold {
    Points position;  // as solved: the ground's springs compressed under the weight
    Eigen::Vector2d knot_m = Eigen::Vector2d::Zero();
    std::vector<HeldThread> threads;
    Eigen::VectorXd edge_tension_N;  // the edges' constraint forces (positive: pulled)
    double length_factor = 0;  // the common factor s: length_k = s ratio_k R
    double bending_energy_J = 0;  // sum 1/2 k_bend theta^2 above the circle
    double max_edge_error_m = 0;  // largest | |e| - l |
    int solves = 0;               // Ceres solves it took
};

// The equilibrium at these absolute thread lengths: minimum of bending energy + gravity + the
// ground springs (k_ground, as in the simulator), the edges held at l and each thread to
// |tie - knot| <= length (an inequality: a slack thread carries nothing), the knot free. Solved
// with Ceres (positions, augmented Lagrangian for the edges and threads) from `start` (or the
// circle on the ground with the knot at its centre). Throws InputError when it does not converge.
ThreadHold solve_thread_equilibrium(const Model& model, const std::vector<ThreadTie>& ties,
                                    const std::vector<double>& lengths_m,
                                    const ThreadHold* start = nullptr);

// The layout at a stored energy: the lengths shortened together (length_k = s ratio_k R, R the
// radius) from where the circle just holds them until the equilibrium's bending energy is
// `stored_energy_J` (to 1e-10 relative): a continuation in s, then a bracketed secant. Throws
// InputError when no equilibrium stores that energy (the threads cannot bend the ring so far,
// or the shape snaps through it). Slack threads are allowed here (reported with zero tension).
ThreadHold hold_at_energy(const Model& model, const std::vector<ThreadTie>& ties,
                          double stored_energy_J);

// Why a hold cannot be built, empty when it can: a slack thread (to be held at its length it
// would have to push: a thread only pulls), a thread that crosses the strip, a knot outside the
// ring. `violation_m` says by how much (slack in m; 1 mm for a crossing), for an optimiser.
std::string hold_problems(const ThreadHold& hold, double& violation_m);

// The equilibrium placed as every shape is: lowest particle on the ground, the centre of
// gravity at x = 0 (the weight's sinking of about 1e-8 m undone); the knot moved with it.
void place_hold_on_ground(ThreadHold& hold);

// The layout whose equilibrium at `stored_energy_J`, placed on the ground, comes nearest to
// `target` (placed likewise, as many particles): least squares over the K arc positions and
// the K - 1 ratios ln(r_k / r_0) (only ratios matter; the energy fixes the scale), Ceres
// Levenberg-Marquardt from `start`. The residual tolerates what cannot be built: a trial layout
// with no equilibrium at that energy, or a thread crossing the strip or a knot outside the ring,
// is a rejected step (the trust region shrinks), and a finite difference that lands there is
// taken the other way; a slack thread costs its slack (a smooth penalty), and one left barely slack
// at the end is shortened to just taut; a particle's surface strain past 0.99 of the ring's yield
// strain costs its excess, so the fit ends on a shape that can be built. rms_m is the RMS
// particle distance. Throws InputError
// when the start itself cannot be held (saying why).
struct ThreadFit {
    std::vector<ThreadTie> ties;
    ThreadHold hold;
    double rms_m = 0;
    int evaluations = 0;         // equilibria solved (each a hold_at_energy)
    int failed_evaluations = 0;  // of them, layouts that could not be held (rejected)
    int iterations = 0;          // Levenberg-Marquardt steps, taken or rejected
    std::string termination;     // why Ceres stopped
};
ThreadFit fit_threads(const Model& model, const Points& target, double stored_energy_J,
                      const std::vector<ThreadTie>& start, int max_iterations = 30);

// Start layouts for a fit of `count` threads, `starts` of them: the `given` ones first, then
// layouts symmetric about the axis through u = 0 and u = 1/2 (a thread on it when K is odd,
// pairs at spreads from even spacing down to a tight group, about each end of the axis), then
// random ones (arc positions uniform, ln ratios in [-0.3, 0.3]) from `seed`. The same for a
// given seed on every machine (the draws are made from std::mt19937_64's raw output).
std::vector<std::vector<ThreadTie>> thread_fit_starts(
    int count, int starts, std::uint64_t seed, const std::vector<std::vector<ThreadTie>>& given = {});

// A fit from each start (threads: OpenMP threads over the starts, 0 the default), the best
// kept: the least RMS distance among the fits that `acceptable` passes (e.g. a shape that can be
// built; empty: every fit), ties to the earlier start, so the answer does not depend on the
// thread count. Every start's outcome is reported; `best` is -1 when none gave a fit.
struct ThreadFitStart {
    std::vector<ThreadTie> start;
    bool ok = false;
    std::string error;  // why it gave no fit (its start cannot be held, or not `acceptable`)
    ThreadFit fit;
};
struct ThreadMultiFit {
    std::vector<ThreadFitStart> starts;
    int best = -1;
};
ThreadMultiFit fit_threads_from_starts(
    const Model& model, const Points& target, double stored_energy_J,
    const std::vector<std::vector<ThreadTie>>& starts, int max_iterations, int threads = 0,
    const std::function<std::string(const ThreadFit&)>& acceptable = {});

// {"knot_m": [x, y], "length_factor": s, "threads": [{at, particle, length_m, tension_N}, ...]}
nlohmann::ordered_json hold_json(const ThreadHold& hold);

}  // namespace ringjump
