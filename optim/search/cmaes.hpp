// CMA-ES (Hansen's (mu/mu_w, lambda)-CMA-ES with cumulative step-size adaptation, rank-one and
// rank-mu updates) for minimisation in a box.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ringjump::optim {

// Evaluates a whole generation at once (so the caller can evaluate it in parallel); returns one
// cost per point, in order. May throw to abort (the exception propagates out of cmaes_minimize).
// Every point passed lies inside the bounds. A NaN or infinite cost is ranked as +infinity (worst)
// and never becomes best_cost; return a large finite cost instead where you can, so the ranking
// still tells bad points apart.
using BatchCost = std::function<std::vector<double>(const std::vector<Eigen::VectorXd>& points)>;

struct CmaesSettings {
    int population = 0;            // lambda >= 2; 0: 4 + floor(3 ln n)
    double initial_step = 0.3;     // sigma0 as a fraction of each bound's range
    // Never exceeded: the last generation is cut short to the evaluations left, its points are
    // evaluated (and may become best_point) but the distribution is not updated with them.
    long max_evaluations = 1000;
    std::optional<double> stop_cost;  // stop after the generation in which a cost <= this is found
    double tolerance_x = 1e-9;        // stop when sigma * max sqrt(diag C) (unit box) falls below
    std::uint64_t seed = 1;
    // A sample y outside the unit box is evaluated at clip(y) and ranked by
    // cost(clip(y)) + bound_penalty * ||y - clip(y)||^2, distances in the unit box (fractions of
    // each range). It only has to break the tie of the flat extension outside the box; it should be
    // of the order of the cost's variation across the box, or larger.
    double bound_penalty = 1.0;
};

struct CmaesResult {
    Eigen::VectorXd best_point;  // always inside the bounds; the start if no cost was finite
    double best_cost = std::numeric_limits<double>::infinity();  // raw (unpenalised), at best_point
    long evaluations = 0;
    int generations = 0;      // batches evaluated, a cut-short last one included
    // "evaluations", "stop cost", "tolerance x", "condition" (of C) or "stagnation"
    std::string stop_reason;
};

// Minimises cost over lower <= x <= upper from the mean `start` (inside the bounds). Besides
// max_evaluations, stop_cost and tolerance_x it stops on "condition", cond(C) > 1e14, and on
// "stagnation", the best (penalised) cost of each of the last 10 + ceil(30 n / lambda) generations
// all within 1e-12 (relative) of each other. Throws std::invalid_argument on bad bounds, start or
// settings, and std::runtime_error if the cost returns the wrong number of values. The result
// depends only on the seed and the costs: same seed, same costs, bitwise the same result.
CmaesResult cmaes_minimize(const BatchCost& cost, const Eigen::VectorXd& lower,
                           const Eigen::VectorXd& upper, const Eigen::VectorXd& start,
                           const CmaesSettings& settings);

}  // namespace ringjump::optim
