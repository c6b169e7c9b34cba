#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/step/velocity_stage.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

// Dense Jacobians of the edge rates e_k . (v_k+1 - v_k) and the turning rates, on the 2N
// velocities (x0, y0, x1, y1, ...).
Eigen::MatrixXd edge_jacobian(const Points& x) {
    const int n = static_cast<int>(x.cols());
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 2 * n);
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d e = edge(x, k);
        g.block<1, 2>(k, 2 * k) = -e.transpose();
        g.block<1, 2>(k, 2 * wrap(k + 1, n)) = e.transpose();
    }
    return g;
}

Eigen::MatrixXd turning_jacobian(const Points& x) {
    const int n = static_cast<int>(x.cols());
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, 2 * n);
    for (int t = 0; t < n; ++t) {
        const TurningGradient g = turning_gradient(x, t);
        j.block<1, 2>(t, 2 * wrap(t - 1, n)) = g.previous.transpose();
        j.block<1, 2>(t, 2 * t) = g.self.transpose();
        j.block<1, 2>(t, 2 * wrap(t + 1, n)) = g.next.transpose();
    }
    return j;
}

Eigen::VectorXd flat(const Points& p) { return Eigen::Map<const Eigen::VectorXd>(p.data(), p.size()); }

// The stage's problem without friction, for a given set of touching particles, solved densely
// (KKT): the stationarity of 1/2 m |v - v-|^2 + 1/2 dt b |J v|^2 minus the ground's work on the
// touching particles, subject to G v = 0.
Eigen::VectorXd dense_stage(const Model& model, const Points& x, const Points& v_minus, double dt,
                            const std::vector<int>& touching) {
    const int n = static_cast<int>(x.cols());
    const double m = model.particle_mass_kg;
    // The ground's impulse dt k d0 + b (d1 - d0), d1 = -(y + dt v_y): an added mass dt b.
    const double kc = dt * model.b_ground;
    const Eigen::MatrixXd g = edge_jacobian(x), j = turning_jacobian(x);
    Eigen::MatrixXd h = m * Eigen::MatrixXd::Identity(2 * n, 2 * n) + dt * model.b_bend * j.transpose() * j;
    Eigen::VectorXd rhs = m * flat(v_minus);
    for (int p : touching) {
        const double height = x(1, p);
        h(2 * p + 1, 2 * p + 1) += kc;
        rhs(2 * p + 1) += -kc * height / dt + (dt * model.k_ground - model.b_ground) * penetration(height);
    }
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    kkt.topLeftCorner(2 * n, 2 * n) = h;
    kkt.topRightCorner(2 * n, n) = g.transpose();
    kkt.bottomLeftCorner(n, 2 * n) = g;
    Eigen::VectorXd full = Eigen::VectorXd::Zero(3 * n);
    full.head(2 * n) = rhs;
    return kkt.fullPivLu().solve(full).head(2 * n);
}

// One application of the stage at positions x to velocities v (v- in, v+ out), from no contacts.
ContactStep apply_stage(VelocityStage& stage, const Model& model, const Points& x,
                        const BendingGeometry& geometry, double dt, Points& v, Points& damper,
                        Points& contact) {
    RingState state{x, v, 0.0};
    const StageReport report = stage.apply(model, ground_law(model, dt), geometry, state, damper, contact);
    v = state.velocity;
    return report.contact;
}

// A deformed ring just above the ground, falling with random velocities, so that part of it
// strikes the ground within the step while the rest moves on.
struct Impact {
    Model model;
    Points x, v;
};

Impact falling_ring(double mu) {
    PhysicalConstants constants;
    constants.mu_static = constants.mu_kinetic = mu;
    // The dish: its flat foot strikes the ground all at once.
    SceneRequest dish;
    dish.shape = "dish";
    dish.level = 2;
    const Scene preset = make_scene(dish, constants);
    Impact scene{preset.model, preset.initial_position, {}};
    scene.x.row(1).array() += 2e-5;  // 20 um above the ground
    std::srand(11);  // Eigen's Random draws from rand()
    scene.v = 0.3 * Points::Random(2, 64);
    scene.v.row(1).array() -= 2.0;  // falling at 2 m/s: the lowest particles arrive within 1e-5 s
    return scene;
}

TEST(VelocityStage, InFlightKeepsMomentaAndEdgeLengthsAndDampsTheBending) {
    const Model model = paper_model(64);
    const RingState flying = testing::ring_in_flight(model, 0.05);
    std::srand(5);
    Points v = flying.velocity + 0.5 * Points::Random(2, 64);
    const Points v_minus = v;
    BendingGeometry geometry;
    geometry.compute(model, flying.position);
    VelocityStage stage;
    Points damper, contact;
    const double dt = 2e-5;
    const ContactStep step = apply_stage(stage, model, flying.position, geometry, dt, v, damper, contact);
    EXPECT_EQ(step.contacts, 0);
    EXPECT_EQ(contact.cwiseAbs().maxCoeff(), 0.0);
    // Internal impulses: no net force, no net torque.
    const Eigen::Vector2d c = flying.position.rowwise().mean();
    auto angular = [&](const Points& u) {
        double l = 0;
        for (int j = 0; j < 64; ++j) {
            const Eigen::Vector2d r = flying.position.col(j) - c;
            l += r.x() * u(1, j) - r.y() * u(0, j);
        }
        return l;
    };
    EXPECT_LT((v.rowwise().sum() - v_minus.rowwise().sum()).norm(), 1e-10);
    EXPECT_NEAR(angular(v), angular(v_minus), 1e-12);
    EXPECT_LT((edge_jacobian(flying.position) * flat(v)).cwiseAbs().maxCoeff(), 1e-11);
    EXPECT_LT(bending_rates(flying.position, v).norm(), bending_rates(flying.position, v_minus).norm());
    // The dampers' impulse is backward Euler at the new rates: -dt b J^T J v+.
    const Eigen::MatrixXd j = turning_jacobian(flying.position);
    const Eigen::VectorXd expected = -dt * model.b_bend * j.transpose() * (j * flat(v));
    EXPECT_LT((flat(damper) - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
    // And the whole stage is the dense solve with no contacts.
    const Eigen::VectorXd dense = dense_stage(model, flying.position, v_minus, dt, {});
    EXPECT_LT((flat(v) - dense).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(VelocityStage, AnImpactIsTheCoupledSolveAndItsContactsAreConsistent) {
    Impact scene = falling_ring(0.0);
    const Points v_minus = scene.v;
    BendingGeometry geometry;
    geometry.compute(scene.model, scene.x);
    VelocityStage stage;
    Points damper, contact;
    const double dt = 1e-5;
    const ContactStep step = apply_stage(stage, scene.model, scene.x, geometry, dt, scene.v, damper, contact);
    ASSERT_GE(step.contacts, 2);
    std::vector<int> touching;
    for (int p = 0; p < 64; ++p)
        if (contact(1, p) > 0) touching.push_back(p);
    EXPECT_EQ(static_cast<int>(touching.size()), step.contacts);
    // The same touching set solved densely gives the same velocities...
    const Eigen::VectorXd dense = dense_stage(scene.model, scene.x, v_minus, dt, touching);
    EXPECT_LT((flat(scene.v) - dense).cwiseAbs().maxCoeff(), 1e-8);
    // ... and the set is consistent: the touching press, no other particle ends in the ground
    // with the element pushing, frictionless contacts push only up.
    const Model& model = scene.model;
    for (int p = 0; p < 64; ++p) {
        if (contact(1, p) > 0) {
            EXPECT_LE(std::abs(contact(0, p)), 1e-12 * contact(1, p)) << p;  // no friction
            continue;
        }
        const double depth_now = penetration(scene.x(1, p));
        const double depth_after = -(scene.x(1, p) + dt * scene.v(1, p));
        const double would_press =
            dt * model.k_ground * depth_now + model.b_ground * (depth_after - depth_now);
        EXPECT_LE(would_press, 1e-12) << p;
    }
    // The ground's impulses are all the momentum the ring lost.
    const Eigen::Vector2d lost = scene.model.particle_mass_kg * (scene.v - v_minus).rowwise().sum();
    EXPECT_NEAR(lost.y(), step.normal_impulse_Ns, 1e-12);
    EXPECT_NEAR(lost.x(), 0.0, 1e-12);
    // The impact dissipates: the stage removes kinetic energy.
    EXPECT_LT(scene.v.squaredNorm(), v_minus.squaredNorm());
}

TEST(VelocityStage, FrictionHoldsWithinTheConeAndSlidesOnItsEdge) {
    for (const double mu : {0.3, 5.0}) {
        Impact scene = falling_ring(mu);
        const Points v_minus = scene.v;
        BendingGeometry geometry;
        geometry.compute(scene.model, scene.x);
        VelocityStage stage;
        Points damper, contact;
        const ContactStep step = apply_stage(stage, scene.model, scene.x, geometry, 1e-5, scene.v, damper, contact);
        ASSERT_GE(step.contacts, 1);
        int held = 0;
        const double speed = v_minus.cwiseAbs().maxCoeff();
        for (int p = 0; p < 64; ++p) {
            if (contact(1, p) <= 0) continue;
            const double friction = contact(0, p), normal = contact(1, p);
            // Coulomb: never more than mu N; inside the cone only when the particle is held,
            // and then it creeps (the grip) at a small fraction of the ring's speed.
            EXPECT_LE(std::abs(friction), mu * normal * (1 + 1e-9)) << "mu " << mu << " particle " << p;
            if (std::abs(friction) < mu * normal * (1 - 1e-6)) {
                ++held;
                EXPECT_LT(std::abs(scene.v(0, p)), 1e-3 * speed) << p;
            } else {
                EXPECT_LE(friction * scene.v(0, p), 0.0) << "friction opposes the sliding, " << p;
            }
        }
        if (mu > 1) {
            EXPECT_EQ(held, step.contacts) << "a strong grip holds every contact";
        }
    }
}

// A ring whose turnings differ: each damper acts with its own turning's b_j, the impulse
// -dt J^T diag(b) J v+ (a damper at a turning taking its neighbour's b fails here: the stretch's
// ends are where neighbours differ).
TEST(VelocityStage, ANonUniformRingsDampersAreEachTurningsOwn) {
    PhysicalConstants c;
    c.segments = {{0.1, 0.3, 2.0, 6.0, 1.5}, {0.55, 0.6, 0.5, 0.2, 1.0}};
    c.payloads = {{0.8, 0.001}};
    const Model model = make_model(c, 64);
    ASSERT_FALSE(model.uniform);
    ASSERT_GT(model.joint_b_bend.maxCoeff(), 5 * model.joint_b_bend.minCoeff());
    const RingState flying = testing::ring_in_flight(model, 0.05);
    std::srand(7);
    Points v = flying.velocity + 0.5 * Points::Random(2, 64);
    BendingGeometry geometry;
    geometry.compute(model, flying.position);
    VelocityStage stage;
    Points damper, contact;
    const double dt = 2e-5;
    apply_stage(stage, model, flying.position, geometry, dt, v, damper, contact);
    const Eigen::MatrixXd j = turning_jacobian(flying.position);
    const Eigen::VectorXd expected = -dt * j.transpose() * (model.joint_b_bend.asDiagonal() * (j * flat(v)));
    EXPECT_LT((flat(damper) - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
    // Each damper dissipates: the power sum b_j rate_j^2 at the new rates is what the impulse does.
    const Eigen::VectorXd rates = j * flat(v);
    const double dissipated = dt * rates.dot(model.joint_b_bend.asDiagonal() * rates);
    EXPECT_NEAR(-flat(damper).dot(flat(v)), dissipated, 1e-9 * dissipated);
}

}  // namespace
}  // namespace ringjump
