#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/model/geometry.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

TEST(Geometry, CircleTurnsTwoPiOverNAtEveryParticle) {
    const Model model = paper_model(64);
    const Points circle = oval_shape(model, 0.0);
    const Eigen::VectorXd angles = turning_angles(circle);
    EXPECT_NEAR(angles.minCoeff(), 2 * kPi / 64, 1e-13);
    EXPECT_NEAR(angles.maxCoeff(), 2 * kPi / 64, 1e-13);
    EXPECT_NEAR(perimeter(circle), kPi * 0.1, 1e-13);
    // A regular 64-gon of perimeter pi d has area (N l^2 / 4) cot(pi / N).
    const double l = kPi * 0.1 / 64;
    EXPECT_NEAR(signed_area(circle), 64 * l * l / 4 / std::tan(kPi / 64), 1e-15);
}

TEST(Geometry, TurningGradientMatchesFiniteDifferences) {
    const Model model = paper_model(16);
    Points x = oval_shape(model, 0.01);
    x += 1e-3 * Points::Random(2, 16);  // break every symmetry
    const double h = 1e-7;
    for (int j : {0, 5, 15}) {
        const TurningGradient g = turning_gradient(x, j);
        const int neighbours[3] = {wrap(j - 1, 16), j, wrap(j + 1, 16)};
        const Eigen::Vector2d analytic[3] = {g.previous, g.self, g.next};
        for (int k = 0; k < 3; ++k)
            for (int axis = 0; axis < 2; ++axis) {
                Points plus = x, minus = x;
                plus(axis, neighbours[k]) += h;
                minus(axis, neighbours[k]) -= h;
                const double numeric = (turning_angle(plus, j) - turning_angle(minus, j)) / (2 * h);
                EXPECT_NEAR(analytic[k](axis), numeric, 1e-5 * std::abs(numeric) + 1e-6);
            }
        EXPECT_LT((g.previous + g.self + g.next).norm(), 1e-9);  // translation invariant
    }
}

TEST(Geometry, SelfDistanceSeesCrossingsAndNearTouches) {
    Points square(2, 8);  // counterclockwise octagon-like square, edges 1
    square << 0, 1, 2, 2, 2, 1, 0, 0,
              0, 0, 0, 1, 2, 2, 2, 1;
    // Edges two apart (0 and 2, meeting the corner particle 2 one edge away) are neighbours
    // by that rule; the nearest others are edge 0 and edge 3, sqrt(2) apart.
    EXPECT_NEAR(min_self_distance(square), std::sqrt(2.0), 1e-12);
    EXPECT_GT(signed_area(square), 0);
    Points bow = square;  // swap two particles: the polygon crosses itself
    bow.col(2).swap(bow.col(6));
    EXPECT_EQ(min_self_distance(bow), 0.0);
}

TEST(Geometry, SpinRateOfARigidlyTurningRingIsItsTurningRate) {
    const Model model = testing::paper_model(32);
    const RingState state = testing::ring_in_flight(model, 0.02);  // 5 rad/s about its centre, drifting
    EXPECT_NEAR(spin_rate(state.position, state.velocity), 5.0, 1e-12);
    // Moving without turning: no spin, whatever the drift.
    Points drift = state.velocity;
    for (Eigen::Index j = 0; j < drift.cols(); ++j) drift.col(j) = Eigen::Vector2d(0.3, 2.0);
    EXPECT_NEAR(spin_rate(state.position, drift), 0.0, 1e-12);
}

// The spin of a ring of unequal masses turning rigidly about its centre of gravity is its turning
// rate: the angular momentum sum m r x v over the moment of inertia sum m r^2, both weighted by
// the masses (an unweighted moment of inertia gives another number whenever the masses differ).
TEST(Geometry, SpinRateOfUnequalMassesIsTheirRigidTurningRate) {
    const int n = 24;
    Points x(2, n);
    Eigen::VectorXd masses(n);
    for (int j = 0; j < n; ++j) {
        const double a = 2 * kPi * j / n;
        x.col(j) = Eigen::Vector2d(0.05 * std::sin(a), 0.05 - 0.03 * std::cos(a));  // an ellipse
        masses(j) = j < n / 3 ? 5e-4 : 5e-5;  // a heavy third
    }
    const Eigen::Vector2d centre = centre_of_gravity(x, &masses);
    const double omega = -3.0;
    Points v(2, n);
    for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d r = x.col(j) - centre;
        v.col(j) = Eigen::Vector2d(0.4, 1.5) + omega * Eigen::Vector2d(-r.y(), r.x());
    }
    EXPECT_NEAR(spin_rate(x, v, &masses), omega, 1e-12);
    // The centre's drift alone carries no spin.
    Points drift(2, n);
    drift.colwise() = Eigen::Vector2d(0.4, 1.5);
    EXPECT_NEAR(spin_rate(x, drift, &masses), 0.0, 1e-12);
}

}  // namespace
}  // namespace ringjump
