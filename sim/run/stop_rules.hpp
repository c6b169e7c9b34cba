// The run loop's fixed numbers and its stop rules: each a question about the state just
// stepped (sim/run/simulate.cpp asks them in order).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <optional>
#include <string>

#include <ringjump/sim/forces/self_contact.hpp>
#include <ringjump/sim/model/ledger.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>
#include <ringjump/sim/step/integrator.hpp>

namespace ringjump {

// The flight look-ahead (RunOptions::look_ahead): its copy steps at this many times the run's
// step, and needs every particle this far above the ground.
inline constexpr double kLookAheadStepFactor = 4;
inline constexpr double kLookAheadMargin_m = 2e-3;

// The centre of gravity of the positions (or velocities) p, and its velocity's components (a
// uniform ring's: the mean, as it always was).
Eigen::Vector2d centre(const Model& model, const Points& p);
double rate_up(const Model& model, const Points& v);
double rate_sideways(const Model& model, const Points& v);

// The run's fixed numbers: the scale energies are measured on, and the height above which no
// particle can touch the ground.
struct RunContext {
    const Model& model;
    double energy_scale;   // J: the stored energy, at least M g R / 100
    double clear_height;   // m
    double gravity;        // m/s^2
};
RunContext run_context(const Model& model, double stored_energy_J);

// Why the step cannot be trusted, or empty.
std::string step_failure(const StepReport& report, const RingState& state);

// In flight with the centre of gravity above the height any particle can reach the ground
// from: nothing touches the ground before the apex.
bool clear_for_good(const RunContext& run, bool in_contact, double cog_height_m);

// Whatever happens next, the centre of gravity can rise no higher than all the mechanical
// energy allows: the apex so far is the apex.
bool energy_spent(const RunContext& run, const StateEnergy& energy, double apex_m);

// The whole ring in flight, rising, clear of the ground by the look-ahead's margin, and on a
// parabola that takes its centre of gravity above the height no particle can reach the ground
// from: worth a look ahead (once a flight). A lower flight's apex need not be the run's: the
// ring lands and may jump again, higher (a ring let go can hop at release before its jump).
bool worth_a_look_ahead(const RunContext& run, bool in_contact, const RingState& state);

// What the self-contact watch saw over some steps.
struct SelfClearance {
    double min_distance_m = std::numeric_limits<double>::infinity();
    bool contact = false;  // a self-contact force acted
    void note(std::optional<double> distance, const SelfContactStep& step) {
        if (distance) min_distance_m = std::min(min_distance_m, *distance);
        contact |= step.pairs > 0;
    }
    void add(const SelfClearance& other) {
        min_distance_m = std::min(min_distance_m, other.min_distance_m);
        contact |= other.contact;
    }
};

}  // namespace ringjump
