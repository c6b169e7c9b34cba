// The ground's force laws against their own physics: the Voigt element's restitution and
// contact time, the static penetration under the ring's weight, Coulomb friction's two
// coefficients, and the dissipation the ledger books against what the laws and the motion give.
// Every expected value is computed here from the laws as stated (README, the model), not from
// numbers the program printed.
#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

#include <ringjump/sim/step/explicit_integrator.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::rotated;

// The ground constants are per particle at N = 64 and scale with the edge length: per particle
// at N they are 64 / N times the reference (README, the model).
double per_particle(double at_64, int particles) { return at_64 * 64.0 / particles; }

// The regular polygon standing on particle 0 (its two edges symmetric about the vertical).
Points polygon_on_a_vertex(const Model& model) {
    Points x = ring_from_bending_angles(model, Eigen::VectorXd::Zero(model.particles));
    place_on_ground(x);
    return x;
}

// The regular polygon resting on the edge from particle N - 1 to particle 0.
Points polygon_on_an_edge(const Model& model) {
    Points x = rotated(polygon_on_a_vertex(model), kPi / model.particles);
    place_on_ground(x);
    return x;
}

// Free response of m x'' = -k x - b x' from x = 0, x' = v0 (x the penetration) until the
// element's force k x + b x' falls to zero: it never pulls, so that is where contact ends.
struct VoigtImpact {
    double contact_time_s, restitution, penetration_at_release_m;
};
VoigtImpact voigt_impact(double m, double k, double b, double v0) {
    const double gamma = b / (2 * m), omega = std::sqrt(k / m - gamma * gamma);
    // k x + b x' = 0 with x = (v0 / omega) e^{-gamma t} sin(omega t): tan(omega t) =
    // -2 gamma omega / (omega^2 - gamma^2), in the second quadrant.
    const double phase = kPi - std::atan2(2 * gamma * omega, omega * omega - gamma * gamma);
    const double t = phase / omega, decay = std::exp(-gamma * t);
    const double rate = v0 * decay * (std::cos(phase) - gamma / omega * std::sin(phase));
    return {t, -rate / v0, v0 / omega * decay * std::sin(phase)};
}

// A nearly rigid ring (bending 1e4 times the strip's, its lowest mode some 20 times faster than
// the contact) with next to no weight, so that its impact on one particle is the element's
// free response with the whole ring's mass.
struct RigidDrop {
    Model model;
    double k, b, v0 = 0.1;
};
RigidDrop rigid_drop(int particles) {
    PhysicalConstants c;
    c.flexural_rigidity_Nm2 *= 1e4;
    c.gravity_m_per_s2 = 1e-6;
    // An underdamped element of damping ratio 0.2 and about 1000 rad/s with the ring's mass.
    const double k = 4600, b = 2 * 0.2 * std::sqrt(k * c.mass_kg);
    c.ground_stiffness_N_per_m = k * particles / 64.0;
    c.ground_damping_Ns_per_m = b * particles / 64.0;
    return {make_model(c, particles), k, b};
}

struct DropRun {
    double contact_time_s = 0, rebound_m_per_s = 0;
    double ground_damper_J = 0;            // booked by the ledger
    double damper_from_motion_J = 0;       // sum of b (d_n+1 - d_n)^2 / dt over contact steps
    double spring_at_release_J = 0;        // 1/2 k d^2 left in the element as it lets go
};

DropRun drop(const RigidDrop& scene, double dt) {
    const Model& model = scene.model;
    RingState state{polygon_on_a_vertex(model), Points::Zero(2, model.particles), 0.0};
    state.velocity.row(1).setConstant(-scene.v0);
    Integrator integrator;
    integrator.start(model, dt, state);
    DropRun run;
    int contact_steps = 0;
    bool released = false;
    for (int step = 0; step < 100000; ++step) {
        const double depth_before = penetration(state.position(1, 0));
        const StepReport report = integrator.step(model, dt, state);
        const double depth_after = penetration(state.position(1, 0));
        if (report.contact.contacts > 0) {
            EXPECT_FALSE(released) << "one contact only";
            ++contact_steps;
            run.damper_from_motion_J +=
                scene.b * (depth_after - depth_before) * (depth_after - depth_before) / dt;
        } else if (contact_steps > 0 && !released) {
            released = true;
            run.spring_at_release_J = 0.5 * scene.k * depth_before * depth_before;
        }
        if (released && state.position.row(1).minCoeff() > 0) break;
    }
    run.contact_time_s = contact_steps * dt;
    run.rebound_m_per_s = state.velocity.row(1).mean();
    run.ground_damper_J = state.ledger.dissipated.ground_damper_J;
    return run;
}

TEST(Ground, AnImpactReboundsWithTheVoigtElementsRestitutionAndContactTime) {
    for (const int particles : {16, 32}) {
        const RigidDrop scene = rigid_drop(particles);
        // The scaling law itself: the model's per-particle constants are the reference's 64 / N.
        ASSERT_NEAR(scene.model.k_ground, per_particle(scene.k * particles / 64.0, particles),
                    1e-9 * scene.k);
        const VoigtImpact expected =
            voigt_impact(scene.model.total_mass(), scene.k, scene.b, scene.v0);
        const DropRun run = drop(scene, 1e-6);
        // The contact lasts 3.2 ms; a step is 1e-6 s.
        // (A factor 2 in k moves it by 30 %, in b by 6 %; the ring's own compliance by 0.1 %.)
        EXPECT_NEAR(run.contact_time_s, expected.contact_time_s, 5e-3 * expected.contact_time_s)
            << "N = " << particles;
        EXPECT_NEAR(run.rebound_m_per_s / scene.v0, expected.restitution, 3e-3)
            << "N = " << particles;
        // Where the energy went: the element's damper, b d'^2 along the motion, and the spring
        // energy it keeps as it lets go; the ledger books the same, and it is what the ring lost.
        const double lost = 0.5 * scene.model.total_mass() * scene.v0 * scene.v0 *
                            (1 - expected.restitution * expected.restitution);
        const double from_laws = run.damper_from_motion_J + run.spring_at_release_J;
        EXPECT_NEAR(run.ground_damper_J, from_laws, 1e-2 * from_laws) << "N = " << particles;
        EXPECT_NEAR(from_laws, lost, 1e-2 * lost) << "N = " << particles;
        EXPECT_NEAR(run.spring_at_release_J,
                    0.5 * scene.k * std::pow(expected.penetration_at_release_m, 2),
                    2e-2 * run.spring_at_release_J);
    }
}

// The polygon on an edge settles under its weight (a bending damper 100 times the paper's makes
// its sag overdamped); then the particles' penetrations times the ground's stiffness per
// particle carry the weight.
TEST(Ground, ARingAtRestSinksByItsWeightOverTheGroundStiffness) {
    for (const int particles : {32, 64, 128}) {
        PhysicalConstants c;
        c.bend_damping_Nm2s *= 100;
        const Model model = make_model(c, particles);
        RingState state{polygon_on_an_edge(model), Points::Zero(2, particles), 0.0};
        Integrator integrator;
        const double dt = 1e-5;
        integrator.start(model, dt, state);
        Points before;
        for (int step = 0; step < 10000; ++step) {
            before = state.position;
            integrator.step(model, dt, state);
        }
        const double k = per_particle(PhysicalConstants{}.ground_stiffness_N_per_m, particles);
        double carried = 0;
        int touching = 0;
        for (int j = 0; j < particles; ++j) {
            carried += k * penetration(state.position(1, j));
            touching += state.position(1, j) < 0;
        }
        const double weight = c.mass_kg * c.gravity_m_per_s2;
        EXPECT_NEAR(carried, weight, 1e-3 * weight) << "N = " << particles;
        EXPECT_GE(touching, 2);
        // Settled: it moves by less than 1e-5 m/s (the drift of the last step; the whole-step
        // velocity of a resting particle carries the half kick the ground takes back).
        EXPECT_LT((state.position - before).cwiseAbs().maxCoeff() / dt, 1e-5) << "settled";
        // The two supports of the polygon's edge: by symmetry each carries its share.
        const double left = penetration(state.position(1, particles - 1));
        const double right = penetration(state.position(1, 0));
        EXPECT_NEAR(left, right, 1e-6 * left);
        if (touching == 2) {
            EXPECT_NEAR(k * left, weight / 2, 1e-3 * weight);
        }
    }
}

// The dish at level 1 (N = 32) pushing off: its flat foot needs friction to hold. The largest
// ratio of friction to normal impulse that holding takes is measured on one run; a static
// coefficient above it must hold every contact, one below it must let some slide, with friction
// then exactly mu_kinetic times the normal impulse. (As the foot lifts, its last particles need
// the most; they slide a step or two before they leave. The sliding ring below slides for long.)
struct Feet {
    double worst_ratio = 0;  // |friction| / normal over the contacts and the steps
    int sliding = 0;         // contacts whose friction is mu_kinetic times the normal impulse
};

Feet push_off(double mu_static, double mu_kinetic) {
    PhysicalConstants c;
    c.mu_static = mu_static;
    c.mu_kinetic = mu_kinetic;
    SceneRequest dish;
    dish.shape = "dish";
    dish.level = 1;
    dish.particles = 32;
    const Scene scene = make_scene(dish, c);
    const Model& model = scene.model;
    RingState state{scene.initial_position, Points::Zero(2, 32), 0.0};
    Integrator integrator;
    const double dt = 1e-5;
    integrator.start(model, dt, state);
    Feet feet;
    for (int step = 0; step < 300; ++step) {  // it leaves the ground at about 3 ms
        integrator.step(model, dt, state);
        for (int j = 0; j < 32; ++j) {
            const double friction = integrator.contact_impulse()(0, j);
            const double normal = integrator.contact_impulse()(1, j);
            if (normal <= 0) continue;
            const double ratio = std::abs(friction) / normal;
            feet.worst_ratio = std::max(feet.worst_ratio, ratio);
            feet.sliding += std::abs(ratio - mu_kinetic) < 1e-9 * mu_kinetic;
        }
    }
    return feet;
}

TEST(Ground, FrictionHoldsBelowTheStaticLimitAndSlidesAtTheKineticOneAbove) {
    const Feet paper = push_off(0.5, 0.3);
    EXPECT_EQ(paper.sliding, 0);
    const double needed = paper.worst_ratio;
    ASSERT_GT(needed, 0.03);  // the foot does need holding
    ASSERT_LT(needed, 0.3);
    // Static coefficients a quarter above and a fifth below what holding takes; the kinetic one
    // below both, so that a law taking one for the other fails.
    const double mu_kinetic = 0.5 * needed;
    const Feet holds = push_off(1.25 * needed, mu_kinetic);
    EXPECT_EQ(holds.sliding, 0);
    EXPECT_NEAR(holds.worst_ratio, needed, 1e-6 * needed);  // held is held, whatever mu
    const Feet slides = push_off(0.8 * needed, mu_kinetic);
    EXPECT_GT(slides.sliding, 0);
    EXPECT_LE(slides.worst_ratio, 0.8 * needed * (1 + 1e-9));  // no held contact beyond mu_static
}

// A ring sliding on the ground (thrown along it at 0.3 m/s) slows at mu_kinetic g until it
// rolls: the friction is mu_kinetic times the normal force, which is its weight plus what stops
// its fall as it sags, so by momentum dv_x = -mu_kinetic (g dt + dv_y). The friction dissipated,
// mu_kinetic
// times the normal force times the slip of each sliding particle, with the normal force from the
// Voigt law and the motion (on a softer ground, so the penetration is resolved), is what the
// ledger books.
TEST(Ground, ASlidingRingDeceleratesAtMuKineticGAndTheLedgerBooksItsFriction) {
    PhysicalConstants c;
    c.ground_stiffness_N_per_m = 1e4;  // 1e6 at the paper's: a penetration of 2 um, not 20 nm
    c.ground_damping_Ns_per_m = 30;
    const int particles = 64;
    const Model model = make_model(c, particles);
    RingState state{polygon_on_an_edge(model), Points::Zero(2, particles), 0.0};
    state.velocity.row(0).setConstant(0.3);
    Integrator integrator;
    const double dt = 5e-6;
    integrator.start(model, dt, state);
    const double k = per_particle(c.ground_stiffness_N_per_m, particles);
    const double b = per_particle(c.ground_damping_Ns_per_m, particles);
    double friction_from_laws = 0;
    // Let the drop onto the softer ground settle (2 ms), then measure 20 ms of sliding.
    const int settle = 400, measured = 4000;
    Eigen::Vector2d v_start = Eigen::Vector2d::Zero();
    double t_start = 0;
    for (int step = 0; step < settle + measured; ++step) {
        if (step == settle) {
            v_start = state.velocity.rowwise().mean();
            t_start = state.time_s;
        }
        const Points before = state.position;
        integrator.step(model, dt, state);
        for (int j = 0; j < particles; ++j) {
            const double d0 = penetration(before(1, j)), d1 = penetration(state.position(1, j));
            if (d0 <= 0) continue;
            // The element's impulse over the step, spring at its start, damper on the rate.
            const double normal = std::max(dt * k * d0 + b * (d1 - d0), 0.0);
            const double slip = std::abs(state.position(0, j) - before(0, j));
            friction_from_laws += c.mu_kinetic * normal * slip / dt;
        }
    }
    const double span = state.time_s - t_start;
    const Eigen::Vector2d change = state.velocity.rowwise().mean() - v_start;
    const double expected = c.mu_kinetic * (c.gravity_m_per_s2 * span + change.y());
    EXPECT_NEAR(-change.x(), expected, 1e-3 * expected);
    // The sag's share is small: the deceleration is mu_kinetic g to within 10 %.
    EXPECT_NEAR(-change.x() / span, c.mu_kinetic * c.gravity_m_per_s2,
                0.1 * c.mu_kinetic * c.gravity_m_per_s2);
    // Still sliding at the end: the contact point has not come to rest.
    EXPECT_GT(state.velocity.row(0).mean(), 0.1);
    const double booked = state.ledger.dissipated.friction_J;
    EXPECT_GT(booked, 0);
    EXPECT_NEAR(booked, friction_from_laws, 0.02 * friction_from_laws);
}

// The explicit baseline's Voigt ground never pulls: on a particle leaving it faster than the
// spring pushes, the damper is clamped to cancel the spring, no more. Its impulse on the ring, the
// change of the centre of gravity's momentum against the same ring clear of the ground, is then
// dt (k d + max(-b v, -k d)): zero for a fast rise, the spring less the damper for a slow one.
TEST(Ground, TheExplicitBaselinesGroundNeverPulls) {
    const Model model = testing::paper_model(64);
    const double depth = 1e-6, dt = 1e-8;
    auto rise = [&](double lift_m, double rising_m_per_s) {
        RingState state{oval_shape(model, 0.0), Points::Zero(2, model.particles), 0.0};
        state.position.row(1).array() += lift_m;
        state.velocity.row(1).setConstant(rising_m_per_s);
        ExplicitIntegrator integrator;
        integrator.start(model, dt, state);
        integrator.step(model, dt, state);
        return state.velocity.row(1).mean();
    };
    for (const double rising : {1.0, 1e-4}) {
        const double spring = model.k_ground * depth;  // on particle 0 alone, the circle's lowest
        const double expected = dt * (spring + std::max(-model.b_ground * rising, -spring)) / model.total_mass();
        const double gained = rise(-depth, rising) - rise(1e-3, rising);
        EXPECT_GE(gained, -1e-12) << "rising at " << rising << " m/s";
        EXPECT_NEAR(gained, expected, 1e-9 * std::abs(spring * dt / model.total_mass())) << "rising at " << rising;
    }
}

}  // namespace
}  // namespace ringjump
