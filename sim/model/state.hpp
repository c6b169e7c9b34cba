// The mutable state of a ring: everything a step reads and changes, so that a state can be
// copied (branched), saved and resumed. What a step derives from it (forces, factorisations)
// lives in the integrator's workspace.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include <ringjump/sim/model/ledger.hpp>
#include <ringjump/sim/model/points.hpp>

namespace ringjump {

// The ground's hold on one particle, which Coulomb friction remembers from step to step: free,
// touching and held (stick), or touching and sliding against a friction impulse.
enum class ContactMode : unsigned char { free, stick, slide };

struct RingState {
    RingState() = default;
    // A ring at x with velocities v at time t, before any step (the integrator's start() sets
    // its memory).
    RingState(Points x, Points v, double t = 0) : position(std::move(x)), velocity(std::move(v)), time_s(t) {}

    Points position;  // x_n, m
    Points velocity;  // v_n, m/s, on the edge constraints' tangent
    double time_s = 0;

    // The integrator's memory, set by its start() (empty before):
    Points drift_velocity;             // u_n-1/2 = (x_n - x_n-1) / dt, what brought it to x_n
    std::vector<ContactMode> contact;  // per particle, as the last step left it
    Eigen::VectorXd slide_impulse;     // per particle: the friction impulse of a sliding one, N s
    Eigen::VectorXd edge_multipliers;  // the edge constraints' last multipliers (SHAKE's guess)
    Ledger ledger;                     // the energy balance up to t_n-1

    [[nodiscard]] int particles() const { return static_cast<int>(position.cols()); }
};

}  // namespace ringjump
