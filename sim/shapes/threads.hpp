// Thread-held shapes, as the paper builds them: K threads tied to the ring and crossing at one
// free knot; the static equilibrium of the ring (bending, gravity, ground) with its threads.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>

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
// The geometric part of hold_problems alone: a thread through the strip, the knot outside.
std::string hold_geometry_problems(const ThreadHold& hold, double& violation_m);

// The equilibrium placed as every shape is: lowest particle on the ground, the centre of
// gravity at x = 0 (the weight's sinking of about 1e-8 m undone); the knot moved with it.
void place_hold_on_ground(ThreadHold& hold);

}  // namespace ringjump
