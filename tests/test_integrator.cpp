#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/step/integrator.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::angular_momentum;
using testing::ring_in_flight;
using testing::undamped_model;

// Undamped ring in free fall above the ground, vibrating (it starts as an oval with 0.05 J
// stored), tilted, translating and spinning, for 100 ms.
struct FreeFlight {
    double worst_ledger_error = 0;  // |E_n - constraint work - E_0|, fraction of 0.05 J
    double worst_energy_error = 0;  // whole-step energy, same scale
    double worst_strain = 0;
    double momentum_x_error = 0, momentum_y_error = 0, spin_error = 0;  // relative
    double lowest_m = 0;
    double dissipated_J = 0;
};

FreeFlight fly(double dt) {
    const Model model = undamped_model(64);
    RingState state = ring_in_flight(model, 0.05);
    Integrator integrator;
    integrator.start(model, dt, state);
    const double initial_energy = state_energy(model, state).total();
    const Eigen::Vector2d momentum = model.particle_mass_kg * state.velocity.rowwise().sum();
    const double spin = angular_momentum(model, state);
    FreeFlight result;
    double ledger_start = 0;
    const int steps = static_cast<int>(std::lround(0.1 / dt));
    for (int n = 1; n <= steps; ++n) {
        integrator.step(model, dt, state);
        const Ledger& ledger = state.ledger;
        if (n == 1) ledger_start = ledger.energy_J;
        result.worst_ledger_error =
            std::max(result.worst_ledger_error,
                     std::abs(ledger.energy_J - ledger.constraint_work_J - ledger_start) / 0.05);
        result.worst_energy_error = std::max(
            result.worst_energy_error,
            std::abs(state_energy(model, state).total() - initial_energy) / 0.05);
        result.worst_strain = std::max(result.worst_strain, max_edge_strain(model, state.position));
    }
    const Eigen::Vector2d now = model.particle_mass_kg * state.velocity.rowwise().sum();
    result.momentum_x_error = std::abs(now.x() - momentum.x()) / std::abs(momentum.x());
    const double expected_y = momentum.y() - model.weight_N() * state.time_s;
    result.momentum_y_error = std::abs(now.y() - expected_y) / std::abs(momentum.y());
    result.spin_error = std::abs(angular_momentum(model, state) - spin) / std::abs(spin);
    result.lowest_m = state.position.row(1).minCoeff();
    result.dissipated_J = state.ledger.dissipated.total();
    return result;
}

TEST(Integrator, FreeFlightConservesEnergyAndMomentaAndEdgeLengths) {
    const FreeFlight coarse = fly(1e-5), fine = fly(5e-6);
    // Nothing touched the ground and nothing dissipated.
    EXPECT_GT(coarse.lowest_m, 0.5);
    EXPECT_EQ(coarse.dissipated_J, 0.0);
    // The ledger's energy is conserved up to the O(dt^2) error of the nonlinear bending springs:
    // measured 4.7e-6 at 1e-5 s, and a quarter of that at half the step.
    EXPECT_LT(coarse.worst_ledger_error, 1e-5);
    EXPECT_NEAR(coarse.worst_ledger_error / fine.worst_ledger_error, 4.0, 0.6);
    // The whole-step energy oscillates with the Verlet error: bounded, of order (omega dt)^2.
    EXPECT_LT(coarse.worst_energy_error, 1e-3);
    EXPECT_LT(coarse.worst_strain, 1e-12);
    // Momentum: horizontal kept, vertical changed by gravity alone, spin kept, to the rounding
    // of 10^4 steps (measured 5e-14 at most; 1e-10 for spin while the drift's velocity
    // correction was a difference of positions divided by dt).
    EXPECT_LT(coarse.momentum_x_error, 1e-12);
    EXPECT_LT(coarse.momentum_y_error, 1e-12);
    EXPECT_LT(coarse.spin_error, 1e-12);
}

// A fine ring high in the air: its edges are differences of coordinates of several metres, so
// they carry rounding error of 1e-13 of an edge; the constraints must not ask for less (a
// 0.26 s flight at N = 128 once failed so).
TEST(Integrator, FineRingHighInFlightKeepsItsConstraints) {
    const Model model = testing::paper_model(256);
    RingState state = ring_in_flight(model, 0.05);
    state.position.row(1).array() += 5.0;
    Integrator integrator;
    const double dt = 2.5e-6;
    integrator.start(model, dt, state);
    for (int n = 0; n < 2000; ++n)
        ASSERT_TRUE(integrator.step(model, dt, state).constraints_held) << "step " << n;
    EXPECT_LT(max_edge_strain(model, state.position), 1e-11);
}

// The shape of a vibrating ring at t = 10 ms, relative to its centre of gravity.
Points shape_after(const Model& model, double dt) {
    RingState state = ring_in_flight(model, 0.05);
    Integrator integrator;
    integrator.start(model, dt, state);
    const int steps = static_cast<int>(std::lround(0.01 / dt));
    for (int n = 0; n < steps; ++n) integrator.step(model, dt, state);
    return state.position.colwise() - centre_of_gravity(state.position);
}

// Observed order from three steps h, h/2, h/4.
double observed_order(const Model& model, double h) {
    const Points a = shape_after(model, h), b = shape_after(model, h / 2),
                 c = shape_after(model, h / 4);
    const double order = std::log2((a - b).norm() / (b - c).norm());
    std::cout << "observed order " << order << "\n";
    return order;
}

TEST(Integrator, UndampedVibrationConvergesAtSecondOrder) {
    // Velocity Verlet with exact constraints (RATTLE) is second order.
    EXPECT_NEAR(observed_order(undamped_model(32), 1e-5), 2.0, 0.15);
}

TEST(Integrator, DampedVibrationConvergesAtFirstOrder) {
    // The bending damper is backward Euler: first order once it matters.
    PhysicalConstants c;
    c.bend_damping_Nm2s *= 5;  // make the damper's error dominate the spring's
    EXPECT_NEAR(observed_order(make_model(c, 32), 1e-5), 1.0, 0.15);
}

}  // namespace
}  // namespace ringjump
