// The ground's law at one particle, alone (sim/forces/contact_law.hpp): a mode's effective mass and
// target velocity against the Voigt element's impulse as stated, and each switch of the judge.
#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/forces/contact_law.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

GroundLaw paper_law(double dt = 1e-5) { return ground_law(testing::paper_model(64), dt); }

// The velocity after the stage for a particle acted on by nothing but the ground: v+ = v^.
// Its impulse must then be the Voigt element's, dt k d0 + b (d1 - d0) with d1 = -(y + dt v+_y),
// written here from the law's statement, not from the code's effective mass.
TEST(ContactLaw, AHeldParticlesResponseIsTheVoigtElementsImpulse) {
    const GroundLaw law = paper_law();
    for (const double height : {-2e-8, -1e-9, 0.0, 1e-7}) {
        const ParticleContact held = begin_step(law, ContactMode::stick, 0.0, height, -0.05);
        ASSERT_EQ(held.mode, ContactMode::stick);
        const Eigen::Vector2d v_minus(0.3, -0.05);
        const ContactResponse r = respond(law, held, height, v_minus);
        const double vy = r.target_velocity.y();
        const double d0 = std::max(-height, 0.0), d1 = -(height + law.dt * vy);
        const double voigt = law.dt * law.k * d0 + law.b * (d1 - d0);
        EXPECT_NEAR(law.mass * (vy - v_minus.y()), voigt, 1e-12 * std::abs(voigt) + 1e-18) << height;
        // The grip: a tangential mass 1e4 times the particle's, so it keeps 1e-4 of its speed.
        EXPECT_NEAR(r.target_velocity.x(), 0.3 / (1 + GroundLaw::kGripMass), 1e-15);
        EXPECT_NEAR(r.inverse_mass.x() * law.mass * (1 + GroundLaw::kGripMass), 1.0, 1e-12);
        EXPECT_NEAR(1.0 / r.inverse_mass.y(), law.mass + law.dt * law.b, 1e-15);
    }
    // Free: the particle's own mass, its own velocity.
    const ParticleContact free = begin_step(law, ContactMode::free, 0.0, 1e-3, 0.1);
    const ContactResponse r = respond(law, free, 1e-3, {0.1, 0.2});
    EXPECT_EQ(r.target_velocity, Eigen::Vector2d(0.1, 0.2));
    EXPECT_EQ(r.inverse_mass, Eigen::Vector2d::Constant(1.0 / law.mass));
    // Sliding: free in x but for the friction impulse it slides against.
    const ParticleContact sliding = begin_step(law, ContactMode::slide, -2e-6, 0.0, 0.0);
    EXPECT_NEAR(respond(law, sliding, 0.0, {0.1, 0.0}).target_velocity.x(), 0.1 - 2e-6 / law.mass,
                1e-15);
}

TEST(ContactLaw, AParticleArrivingWithinTheStepStartsHeld) {
    const GroundLaw law = paper_law(1e-5);
    // 10 um up, falling at 2 m/s: it reaches the ground within the step (20 um).
    EXPECT_EQ(begin_step(law, ContactMode::free, 0.0, 1e-5, -2.0).mode, ContactMode::stick);
    // Falling at 0.5 m/s it does not (5 um); rising it does not.
    EXPECT_EQ(begin_step(law, ContactMode::free, 0.0, 1e-5, -0.5).mode, ContactMode::free);
    EXPECT_EQ(begin_step(law, ContactMode::free, 0.0, -1e-9, 1.0).mode, ContactMode::free);
    // What friction remembers is kept.
    const ParticleContact sliding = begin_step(law, ContactMode::slide, 3e-7, 0.0, 0.0);
    EXPECT_EQ(sliding.mode, ContactMode::slide);
    EXPECT_EQ(sliding.slide_impulse, 3e-7);
    EXPECT_TRUE(sliding.slid);
}

// A solve's answer for a particle with ground impulse (friction, normal) = `impulse`: v+ - v- =
// impulse / m with no chain impulse.
struct Answer {
    Eigen::Vector2d v_minus, v_plus, chain;
};
Answer with_ground_impulse(const GroundLaw& law, Eigen::Vector2d impulse,
                           Eigen::Vector2d v_minus = {0.0, 0.0}) {
    return {v_minus, v_minus + impulse / law.mass, Eigen::Vector2d::Zero()};
}

TEST(ContactLaw, StaticFrictionHoldsUpToMuStaticAndThenSlidesAtMuKinetic) {
    GroundLaw law = paper_law();
    law.mu_static = 0.5;
    law.mu_kinetic = 0.3;
    const double normal = 1e-6;
    for (const double ratio : {0.0, 0.2, 0.49, -0.49}) {
        ParticleContact held = begin_step(law, ContactMode::stick, 0.0, 0.0, 0.0);
        const Answer a = with_ground_impulse(law, {ratio * normal, normal});
        EXPECT_EQ(judge(law, held, 0.0, a.v_minus, a.v_plus, a.chain), Judgement::holds) << ratio;
        EXPECT_EQ(held.mode, ContactMode::stick);
    }
    for (const double sign : {1.0, -1.0}) {
        ParticleContact held = begin_step(law, ContactMode::stick, 0.0, 0.0, 0.0);
        const Answer a = with_ground_impulse(law, {sign * 0.51 * normal, normal});
        EXPECT_EQ(judge(law, held, 0.0, a.v_minus, a.v_plus, a.chain), Judgement::switched);
        EXPECT_EQ(held.mode, ContactMode::slide);
        // Kinetic friction, mu_kinetic times the normal impulse, in the direction the grip
        // needed (against the sliding it stops holding).
        EXPECT_DOUBLE_EQ(held.slide_impulse, sign * 0.3 * normal);
        EXPECT_EQ(held.friction_switches, 1);
        EXPECT_TRUE(held.slid);
    }
}

TEST(ContactLaw, ASlidingParticleFollowsTheNormalImpulseAndSticksWhenFrictionWouldReverseIt) {
    GroundLaw law = paper_law();
    law.mu_kinetic = 0.3;
    // Sliding to +x, friction to -x: the slide impulse follows the normal impulse.
    ParticleContact sliding = begin_step(law, ContactMode::slide, -0.3e-6, 0.0, 0.0);
    Answer a = with_ground_impulse(law, {-0.3e-6, 2e-6}, {0.5, 0.0});
    EXPECT_EQ(judge(law, sliding, 0.0, a.v_minus, a.v_plus, a.chain), Judgement::slide_impulse_moved);
    EXPECT_DOUBLE_EQ(sliding.slide_impulse, -0.3 * 2e-6);
    EXPECT_EQ(sliding.mode, ContactMode::slide);
    // The same again: it holds.
    a = with_ground_impulse(law, {-0.6e-6, 2e-6}, {0.5, 0.0});
    EXPECT_EQ(judge(law, sliding, 0.0, a.v_minus, a.v_plus, a.chain), Judgement::holds);
    // Friction that would push it back the way it came (its velocity after the step along the
    // friction impulse): it sticks.
    a = with_ground_impulse(law, {-0.6e-6, 2e-6}, {-1e-3, 0.0});
    EXPECT_EQ(judge(law, sliding, 0.0, a.v_minus, a.v_plus, a.chain), Judgement::switched);
    EXPECT_EQ(sliding.mode, ContactMode::stick);
}

TEST(ContactLaw, TheElementNeverPullsAndAFreeParticleThatWouldPressIsTakenIn) {
    const GroundLaw law = paper_law();
    ParticleContact held = begin_step(law, ContactMode::stick, 0.0, 0.0, 0.0);
    const Answer pulling = with_ground_impulse(law, {0.0, -1e-9});
    EXPECT_EQ(judge(law, held, 0.0, pulling.v_minus, pulling.v_plus, pulling.chain), Judgement::switched);
    EXPECT_EQ(held.mode, ContactMode::free);
    // Free, 0.1 um above the ground at rest, but the solve (its neighbours' pull) takes it 1 um
    // into the ground within the step: the element would press, so it is taken in.
    ParticleContact free = begin_step(law, ContactMode::free, 0.0, 1e-7, 0.0);
    ASSERT_EQ(free.mode, ContactMode::free);
    const Eigen::Vector2d still(0.0, 0.0), sinking(0.0, -1.1e-6 / law.dt);
    EXPECT_EQ(judge(law, free, 1e-7, still, sinking, Eigen::Vector2d::Zero()), Judgement::switched);
    EXPECT_EQ(free.mode, ContactMode::stick);
    // Free and above the ground after the step: it stays free.
    ParticleContact above = begin_step(law, ContactMode::free, 0.0, 1e-3, 0.0);
    EXPECT_EQ(judge(law, above, 1e-3, still, still, Eigen::Vector2d::Zero()), Judgement::holds);
}

TEST(ContactLaw, AParticleSwitchesAtMostTheCapTimesAStep) {
    const GroundLaw law = paper_law();
    ParticleContact p = begin_step(law, ContactMode::stick, 0.0, 0.0, 0.0);
    const Answer pulling = with_ground_impulse(law, {0.0, -1e-9});
    const Eigen::Vector2d still(0.0, 0.0), sinking(0.0, -0.01);
    int switches = 0;
    for (int round = 0; round < 10; ++round) {
        // Pulls when held, presses when free: the cycle of a particle at zero force.
        const bool held = p.mode != ContactMode::free;
        const Judgement j = held ? judge(law, p, -1e-6, pulling.v_minus, pulling.v_plus, pulling.chain)
                                 : judge(law, p, -1e-6, still, sinking, Eigen::Vector2d::Zero());
        switches += j == Judgement::switched;
    }
    EXPECT_EQ(switches, GroundLaw::kMaxSwitches);
    EXPECT_TRUE(p.capped());
}

}  // namespace
}  // namespace ringjump
