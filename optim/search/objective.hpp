// The shape objective: free profile parameters at a fixed stored energy in, a score out (apex
// height or energy conversion), with the shape's distance from validity as constraints.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump::optim {

enum class Goal {
    height,      // apex of the centre of gravity [m]
    conversion,  // M g (h_apex - h_start) / dU
    distance,    // how far the centre of gravity lands sideways: |x at the apex - x at rest| [m]
};
const char* goal_name(Goal goal);
Goal parse_goal(const std::string& name);  // InputError for anything but height, conversion, distance

// One free number of a curvature profile, by name: cosines[i], sines[i], nodes[i],
// bumps[i].at, bumps[i].width or bumps[i].height (i from 0).
struct Variable {
    std::string name;
    double lower = 0, upper = 0;
};

// Reads and writes a named number of a profile; InputError for a name the profile lacks.
double profile_parameter(const CurvatureProfile& profile, const std::string& name);
void set_profile_parameter(CurvatureProfile& profile, const std::string& name, double value);

// Robust design: the score is a statistic of the goal over fixed draws of a fit's posterior,
// each draw's ring holding the shape at the stored energy. The draws are made once (common
// random numbers): the same for every shape, so the objective stays smooth and deterministic.
struct RobustGoal {
    std::vector<PhysicalConstants> draws;
    bool quantile = false;  // the q-quantile of the draws' goal values; else their mean
    double q = 0.1;
};

// What is searched, fixed for a whole search.
struct ShapeObjective {
    Model model;
    ShapeSpec base;  // its profile holds the fixed numbers; its stored energy is the one held
    std::vector<Variable> variables;
    Goal goal = Goal::height;
    RunOptions run;
    // The global stage's step, when it explores at a coarser step than the polish (run.dt_s):
    // the landscape is smooth and the coarse step's error systematic, so the coarse optimum
    // is near the fine one, which the local polish then finds at the fine step. A global stage
    // with no polish after it searches at run.dt_s. A non-uniform ring explores at this step
    // shortened as its stiffest, lightest part shortens the stable step (exploring()).
    std::optional<double> explore_dt_s;
    std::optional<RobustGoal> robust;
    // The farthest jump at a height: a shape whose apex is below this scores as infeasible, by
    // its shortfall (distance only; 0: any height).
    double min_height_m = 0;

    [[nodiscard]] int dimension() const { return static_cast<int>(variables.size()); }
    [[nodiscard]] Eigen::VectorXd lower() const;
    [[nodiscard]] Eigen::VectorXd upper() const;
    // The variables' values in the base profile (InputError when outside their bounds).
    [[nodiscard]] Eigen::VectorXd start() const;
    // The base spec with the variables set to x.
    [[nodiscard]] ShapeSpec spec_at(const Eigen::VectorXd& x) const;
    // The same objective at the exploration step (itself when there is none).
    [[nodiscard]] ShapeObjective exploring() const;
};

// Checks names, bounds and the base shape; InputError saying what is wrong.
void validate(const ShapeObjective& objective);

// Validity as inequality constraints, each <= 0 when met and scaled to be of order one near
// its limit: clearance (1 mm), strain (the yield strain), stand offset (1 mm). A shape that does
// not close gets 1 + its closure gap in mm on all three, so the set is never empty of meaning.
constexpr int kConstraintCount = 3;
using Constraints = std::array<double, kConstraintCount>;
Constraints validity_constraints(const ShapeValidity& validity);

struct Evaluation {
    bool valid = false;        // the shape was valid and its run stable
    bool unstable = false;     // valid, but the run went unstable (counted, scored as invalid)
    Constraints constraints{};
    // Height [m] or conversion of a valid shape (never negative); otherwise minus the summed
    // positive constraint values, minus one more for an unstable run: a smooth penalty that
    // ranks every invalid shape below every valid one and grows with the distance from validity.
    // With a height to reach (min_height_m), a valid jump below it scores minus its relative
    // shortfall, in (-1, 0), and every invalid shape one less than otherwise.
    double score = 0;
    Outcome outcome;           // of the run (when valid); of the nominal model when robust
    std::vector<double> draw_goals;  // robust: the goal at each draw, in draw order
};

// Builds the shape at x; only a valid shape is simulated. Never throws for a bad x inside the
// bounds, never returns a non-finite score.
Evaluation evaluate(const ShapeObjective& objective, const Eigen::VectorXd& x);

}  // namespace ringjump::optim
