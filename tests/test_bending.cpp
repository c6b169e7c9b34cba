#include <gtest/gtest.h>

#include "bending.hpp"
#include "geometry.hpp"
#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

TEST(Bending, ForcesAreMinusTheGradientOfTheEnergy) {
    const Model model = paper_model(32);
    Points x = oval_shape(model, 0.05);
    x += 2e-4 * Points::Random(2, 32);
    Points force = Points::Zero(2, 32);
    add_bending_forces(model, x, force);
    const double h = 1e-8;
    double worst = 0;
    for (int j = 0; j < 32; ++j)
        for (int axis = 0; axis < 2; ++axis) {
            Points plus = x, minus = x;
            plus(axis, j) += h;
            minus(axis, j) -= h;
            const double numeric =
                -(bending_energy(model, plus) - bending_energy(model, minus)) / (2 * h);
            worst = std::max(worst, std::abs(force(axis, j) - numeric));
        }
    EXPECT_LT(worst, 1e-6 * force.cwiseAbs().maxCoeff());
}

TEST(Bending, CircleStoresNothingAndTheOvalWhatItWasGiven) {
    const Model model = paper_model(64);
    EXPECT_NEAR(bending_energy(model, oval_shape(model, 0.0)), 0.0, 1e-20);
    EXPECT_NEAR(bending_energy(model, oval_shape(model, 0.0793)), 0.0793, 1e-12);
}

TEST(Bending, DamperDissipatesAndKeepsMomenta) {
    const Model model = paper_model(64);
    const Points x = oval_shape(model, 0.05);
    Points v = Points::Random(2, 64);
    const Eigen::Vector2d momentum = v.rowwise().sum();
    const Eigen::Vector2d c = x.rowwise().mean();
    auto angular = [&](const Points& u) {
        double l = 0;
        for (int j = 0; j < 64; ++j) {
            const Eigen::Vector2d r = x.col(j) - c;
            l += r.x() * u(1, j) - r.y() * u(0, j);
        }
        return l;
    };
    const double angular_before = angular(v);
    const double rates_before = bending_rates(x, v).norm();
    const Points v_before = v;
    BendingDamper damper;
    const double dt = 1e-5;
    BendingGeometry geometry;
    geometry.compute(model, x);
    damper.apply(model, geometry, dt, v);
    EXPECT_LT(bending_rates(x, v).norm(), rates_before);
    EXPECT_LT((v.rowwise().sum() - momentum).norm(), 1e-12);
    EXPECT_NEAR(angular(v), angular_before, 1e-12);
    // Backward Euler: m (v+ - v-) + dt b J^T J v+ = 0, particle by particle.
    Points residual = model.particle_mass_kg * (v - v_before);
    const Eigen::VectorXd rates = bending_rates(x, v);
    for (int j = 0; j < 64; ++j) {
        const TurningGradient g = turning_gradient(x, j);
        const double torque_impulse = dt * model.b_bend * rates(j);
        residual.col(wrap(j - 1, 64)) += torque_impulse * g.previous;
        residual.col(j) += torque_impulse * g.self;
        residual.col(wrap(j + 1, 64)) += torque_impulse * g.next;
    }
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12 * model.particle_mass_kg);
}

}  // namespace
}  // namespace ringjump
