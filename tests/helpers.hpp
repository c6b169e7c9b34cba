// Scenes shared by the tests: the paper's model, rings in flight, and rings on the ground.
#pragma once

#include <cmath>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump::testing {

inline Model paper_model(int particles = 64) { return make_model(PhysicalConstants{}, particles); }

inline Model undamped_model(int particles = 64) {
    PhysicalConstants c;
    c.bend_damping_Nm2s = 0;
    return make_model(c, particles);
}

// Rotates points by `angle` about their centre of gravity.
inline Points rotated(const Points& x, double angle) {
    const Eigen::Vector2d centre = x.rowwise().mean();
    Eigen::Matrix2d r;
    r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
    return (r * (x.colwise() - centre)).colwise() + centre;
}

// A deformed ring high above the ground, tilted, moving and spinning as a rigid body.
inline RingState ring_in_flight(const Model& model, double stored_energy_J) {
    RingState state;
    state.position = rotated(oval_shape(model, stored_energy_J), 0.3);
    state.position.row(1).array() += 1.0;
    const Eigen::Vector2d centre = state.position.rowwise().mean();
    const double spin = 5.0;  // rad/s
    state.velocity.resize(2, model.particles);
    for (int j = 0; j < model.particles; ++j) {
        const Eigen::Vector2d r = state.position.col(j) - centre;
        state.velocity.col(j) = Eigen::Vector2d(0.3, 2.0) + spin * Eigen::Vector2d(-r.y(), r.x());
    }
    return state;
}

inline double angular_momentum(const Model& model, const RingState& s) {
    const Eigen::Vector2d c = s.position.rowwise().mean();
    const Eigen::Vector2d vc = s.velocity.rowwise().mean();
    double l = 0;
    for (int j = 0; j < s.particles(); ++j) {
        const Eigen::Vector2d r = s.position.col(j) - c, u = s.velocity.col(j) - vc;
        l += model.particle_mass_kg * (r.x() * u.y() - r.y() * u.x());
    }
    return l;
}

}  // namespace ringjump::testing
