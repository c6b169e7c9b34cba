// The thread layout nearest a shape: the arc positions and length ratios whose held equilibrium
// (sim/shapes/threads.hpp) comes nearest a target, fitted with Ceres from one start or many.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>
#include <ringjump/sim/shapes/threads.hpp>

namespace ringjump {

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

}  // namespace ringjump
