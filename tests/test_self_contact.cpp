// Self-contact in the dynamics (sim/forces/self_contact.hpp): the law against a case solved by hand,
// the pairs it finds, two lobes driven into each other, the energy balance, and that it leaves
// the paper's scenes alone.
#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/forces/self_contact.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// A particle pressed into a segment, solved by hand: m = 1e-4 kg, k = 1e6 N/m, b = 1e3 N s/m,
// t = 0.15 mm, dt = 1e-5 s; the particle 0.1 mm above the segment (overlap 0.05 mm) at a
// quarter of its length, approaching at 0.5 m/s, the segment at rest.
//   mu = m / (1 + 0.75^2 + 0.25^2) = m / 1.625 = 6.153846e-5 kg
//   A = dt k overlap = 1e-5 * 1e6 * 5e-5 = 5e-4 N s (the spring), B = dt b = 1e-2 kg
//   P = mu (A - B w-) / (mu + B) = 6.153846e-5 * (5e-4 + 5e-3) / (1.00615385e-2)
//     = 3.36391437e-5 N s
TEST(SelfContact, ParticlePressedIntoASegmentAsSolvedByHand) {
    const SelfContactLaw law{1e-4, 1e-5, 1e6, 1e3, 0.15e-3};
    const double mu = pair_effective_mass(law.mass, 0.25);
    EXPECT_NEAR(mu, 1e-4 / 1.625, 1e-18);
    const double impulse = self_contact_impulse(law, 0.1e-3, -0.5, mu);
    EXPECT_NEAR(impulse, 3.36391437e-5, 1e-12);
    // The element's own definition: P = dt k overlap - dt b w+, with w+ = w- + P / mu.
    const double rate_after = -0.5 + impulse / mu;
    EXPECT_NEAR(impulse, law.dt * law.k * 0.05e-3 - law.dt * law.b * rate_after, 1e-15);
    // The damper's share: without it only the spring's dt k overlap.
    SelfContactLaw undamped = law;
    undamped.b = 0;
    EXPECT_NEAR(self_contact_impulse(undamped, 0.1e-3, -0.5, mu), 5e-4, 1e-15);
    // It never pulls: separating fast enough, nothing; not overlapping and at rest, nothing.
    EXPECT_EQ(self_contact_impulse(law, 0.1e-3, 1.0, mu), 0.0);
    EXPECT_EQ(self_contact_impulse(law, 0.2e-3, 0.0, mu), 0.0);
    // Not yet overlapping (0.2 mm, 0.05 mm clear) but arriving at 10 m/s, which would overlap
    // by 0.05 mm after the step: the damper alone on that overlap, P = mu b (delta0 - dt w-) /
    // (mu + B) = 6.153846e-5 * 1e3 * (-5e-5 + 1e-4) / 1.00615385e-2 = 3.05810398e-4 N s.
    EXPECT_NEAR(self_contact_impulse(law, 0.2e-3, -10.0, mu), 3.05810398e-4, 1e-12);

    // Applied to particles: the particle at (0.25, 0.1 mm) above the segment (0, 0)-(1, 0)
    // (units of 1 m along it), as particle 0 against segment 1-2 of a three-column array.
    Points x(2, 3);
    x << 0.25, 0.0, 1.0, 0.1e-3, 0.0, 0.0;
    Points v = Points::Zero(2, 3);
    v(1, 0) = -0.5;
    const SelfContactPair pair{0, 1, 0.25, 0.1e-3, Eigen::Vector2d(0, 1)};
    const std::vector<SelfContactPair> pairs{pair};
    const Eigen::MatrixXd compliance = free_compliance(pairs, 3, law.mass);
    EXPECT_NEAR(compliance(0, 0), 1.0 / mu, 1e-9 / mu);
    const Eigen::VectorXd rates = separation_rates(pairs, v);
    EXPECT_NEAR(rates(0), -0.5, 1e-15);
    const Eigen::VectorXd P = solve_self_contact(law, pairs, compliance, rates);
    Points impulse_on = Points::Zero(2, 3);
    add_pair_impulses(pairs, P, impulse_on);
    const SelfContactStep step = summarise(P);
    EXPECT_EQ(step.pairs, 1);
    EXPECT_NEAR(step.impulse_Ns, impulse, 1e-15);
    // Barycentric split: the particle P up, the segment's ends 0.75 P and 0.25 P down.
    EXPECT_NEAR(impulse_on(1, 0), impulse, 1e-15);
    EXPECT_NEAR(impulse_on(1, 1), -0.75 * impulse, 1e-15);
    EXPECT_NEAR(impulse_on(1, 2), -0.25 * impulse, 1e-15);
    EXPECT_EQ(impulse_on.row(0).cwiseAbs().maxCoeff(), 0.0);
    // No net force, no net moment (about any point: about the origin here).
    EXPECT_NEAR(impulse_on.rowwise().sum().norm(), 0.0, 1e-18);
    double moment = 0;
    for (int j = 0; j < 3; ++j) moment += cross(x.col(j), impulse_on.col(j));
    EXPECT_NEAR(moment, 0.0, 1e-18);
    // With the velocities changed by impulse / m, the pair separates at w+.
    EXPECT_NEAR(separation_rates(pairs, v + impulse_on / law.mass)(0), rate_after, 1e-12);
}

// Two straight strands 0.1 mm apart (a flattened ring): every particle of the straight part
// meets the other strand once (at a vertex of the other strand, one pair, not two), and no
// particle meets its neighbours, however close they are along the strip.
TEST(SelfContact, PairsAreFoundOncePerParticleAndNeverBetweenNeighbours) {
    const int n = 40;
    const double l = 5e-3, gap = 0.1e-3;
    Points x(2, n);
    // Bottom strand left to right (particles 0..19), top strand right to left (20..39), both
    // with particles at the same x: each particle sits exactly over a vertex of the other.
    for (int j = 0; j < n / 2; ++j) {
        x.col(j) = Eigen::Vector2d(j * l, 0);
        x.col(n / 2 + j) = Eigen::Vector2d((n / 2 - 1 - j) * l, gap);
    }
    const std::vector<SelfContactPair> pairs = near_self_pairs(x, 0.15e-3, 0.3e-3);
    std::vector<int> per_particle(n, 0);
    for (const SelfContactPair& p : pairs) {
        ++per_particle[p.particle];
        EXPECT_NEAR(p.distance_m, gap, 1e-12);
        const int apart = std::abs(p.particle - p.segment);
        EXPECT_GT(std::min(apart, n - apart), 1) << p.particle << " against " << p.segment;
        // The normal points from the other strand to the particle.
        EXPECT_NEAR(p.normal.y(), p.particle < n / 2 ? -1.0 : 1.0, 1e-12);
    }
    // The strands' ends (0, 19, 20, 39) face only their neighbour across the fold (0.1 mm of
    // strip, less than the half-turn pi t / 2 a strip needs to meet itself): nothing there.
    for (int j = 0; j < n; ++j) {
        const bool end = j == 0 || j == n / 2 - 1 || j == n / 2 || j == n - 1;
        EXPECT_EQ(per_particle[j], end ? 0 : 1) << "particle " << j;
    }
    // Apart by more than the reach: nothing.
    EXPECT_TRUE(near_self_pairs(x, 0.15e-3, 0.05e-3).empty());
}

// A ring in flight pinched by its initial velocities: top and bottom driven towards each other
// at `speed` (in proportion to the height from the centre), for 30 ms. Its nearest approach to itself (min_self_distance, every step) and the
// ledger's largest imbalance.
struct Pinch {
    double nearest_m = 1e9;
    double worst_residual = 0;  // |E_n + dissipated - constraint work - E_0|, fraction of E_0
    double self_dissipated_J = 0;
    double initial_energy_J = 0;
    int contact_steps = 0;
};

Pinch pinch(double speed, bool self_contact) {
    const Model model = paper_model(64);
    RingState state;
    state.position = ring_from_bending_angles(model, Eigen::VectorXd::Zero(64));
    place_on_ground(state.position);
    state.position.row(1).array() += 1.0;  // far from the ground
    const Eigen::Vector2d centre = centre_of_gravity(state.position);
    state.velocity.resize(2, 64);
    for (int j = 0; j < 64; ++j)  // top down, bottom up, sides still: the ring flattens
        state.velocity.col(j) = Eigen::Vector2d(0, -speed * (state.position(1, j) - centre.y()) /
                                                        (0.5 * model.constants.diameter_m));
    Integrator integrator;
    integrator.set_self_contact(self_contact);
    const double dt = kDefaultTimeStep_s;
    integrator.start(model, dt, state);
    Pinch result;
    result.initial_energy_J = integrator.energy(model, state).total();
    double ledger_start = 0;
    for (int step = 0; step < 2000; ++step) {
        const StepReport report = integrator.step(model, dt, state);
        const Ledger& ledger = state.ledger;
        if (step == 0) ledger_start = ledger.energy_J;
        result.worst_residual = std::max(
            result.worst_residual,
            std::abs(ledger.energy_J + ledger.dissipated.total() - ledger.constraint_work_J - ledger_start) /
                result.initial_energy_J);
        result.nearest_m = std::min(result.nearest_m, min_self_distance(state.position, 0.0));
        result.contact_steps += report.self_contact.pairs > 0;
    }
    result.self_dissipated_J = state.ledger.dissipated.self_contact_J;
    return result;
}

// Driven at 20 m/s (0.25 J) the top and bottom meet in the middle: without self-contact they
// pass through each other; with it they stop at the gap, within 1 % of the thickness (measured:
// 0.149966 mm; the damper meets a pair as it arrives, and the spring's give is a fraction of a
// micrometre). The energy closes as well as in the same run without contact: the imbalance is
// the bending springs' Verlet error at these speeds (1.8e-4 of E_0 either way, measured).
TEST(SelfContact, TwoStrandsDrivenIntoEachOtherStopAtTheGap) {
    const double t = PhysicalConstants{}.strip_thickness_m;
    const Pinch crossing = pinch(20.0, false);
    EXPECT_EQ(crossing.nearest_m, 0.0) << "the strands must cross without self-contact";
    EXPECT_EQ(crossing.contact_steps, 0);
    const Pinch held = pinch(20.0, true);
    EXPECT_GT(held.contact_steps, 10);
    EXPECT_GT(held.nearest_m, 0.99 * t);
    EXPECT_LT(held.nearest_m, 1.01 * t);  // they did touch
    // The Voigt elements only dissipate; the ledger closes as without them.
    EXPECT_GT(held.self_dissipated_J, 0.0);
    EXPECT_LT(held.worst_residual, 1.1 * crossing.worst_residual)
        << "with contact " << held.worst_residual << ", without " << crossing.worst_residual;
}

// The paper's 12 scenes and the optimiser's best shape never come near themselves: with the
// self-contact on or off, the same apex to the last bit, and no contact reported.
TEST(SelfContact, LeavesScenesThatNeverTouchThemselvesBitForBit) {
    std::vector<SceneRequest> requests;
    for (const char* shape : {"cap", "cup", "peanut", "dish"})
        for (int level = 1; level <= 3; ++level) requests.push_back({shape, std::nullopt, level, std::nullopt, {}});
    requests.push_back({RINGJUMP_SOURCE_DIR "/results/optimal-level3.json", std::nullopt, std::nullopt, std::nullopt, {}});
    for (const SceneRequest& request : requests) {
        const Scene scene = make_scene(request, PhysicalConstants{});
        RunOptions off;
        off.self_contact = false;
        const Outcome with = simulate(scene, RunOptions{}), without = simulate(scene, off);
        const std::string what = request.shape + " " + std::to_string(request.level.value_or(0));
        EXPECT_EQ(with.apex_height_m, without.apex_height_m) << what;
        EXPECT_EQ(with.energy_residual, without.energy_residual) << what;
        EXPECT_EQ(with.steps, without.steps) << what;
        EXPECT_FALSE(with.self_contact) << what;
        EXPECT_GT(with.min_self_clearance_m, 0.0) << what;
        EXPECT_EQ(with.dissipated.self_contact_J, 0.0) << what;
    }
}

// Two pairs sharing a particle (it sits between two strands), solved together: each pair's
// impulse is its own law at the rate the other's impulse leaves it.
TEST(SelfContact, PairsSharingAParticleAreSolvedTogether) {
    const SelfContactLaw law{1e-4, 1e-5, 1e6, 1e3, 0.15e-3};
    // Particle 0 between segment 1-2 below (0.1 mm) and segment 3-4 above (0.12 mm).
    Points v = Points::Zero(2, 5);
    v(1, 0) = -0.5;  // moving down, into the lower strand
    const std::vector<SelfContactPair> pairs{{0, 1, 0.5, 0.1e-3, Eigen::Vector2d(0, 1)},
                                             {0, 3, 0.5, 0.12e-3, Eigen::Vector2d(0, -1)}};
    const Eigen::MatrixXd compliance = free_compliance(pairs, 5, law.mass);
    // The pairs share particle 0 only: each answers the other's impulse by -1 / m.
    EXPECT_NEAR(compliance(0, 1), -1.0 / law.mass, 1e-6);
    EXPECT_NEAR(compliance(0, 0), 1.5 / law.mass, 1e-6);
    const Eigen::VectorXd free_rate = separation_rates(pairs, v);
    const Eigen::VectorXd P = solve_self_contact(law, pairs, compliance, free_rate);
    const Eigen::VectorXd after = free_rate + compliance * P;
    for (int i = 0; i < 2; ++i) {
        const double overlap = law.thickness_m - pairs[i].distance_m;
        const double law_impulse = law.dt * law.k * overlap - law.dt * law.b * after(i);
        EXPECT_NEAR(P(i), std::max(law_impulse, 0.0), 1e-10) << "pair " << i;
        EXPECT_GE(P(i), 0.0);
    }
    // The lower pair stops it; the upper one overlaps too, but the particle leaves it faster
    // than its spring would push (by hand: P0 - P1 = 4.06e-5 and P0 + P1 = 1.57e-5 N s if both
    // pushed), and the element never pulls.
    EXPECT_GT(P(0), 0.0);
    EXPECT_EQ(P(1), 0.0);
}

// The case that crossed itself before (results/self-contact-cup.json, a cup whose rim folds
// down through its bottom at 0.22 J): with the forces off its strands pass through each other
// (clearance about minus the thickness); with them on they stop at the gap, and the fast paths
// give the apex and the contact of the step-by-step flight.
TEST(SelfContact, TheCupThatCrossedItselfStopsAtContact) {
    const double t = PhysicalConstants{}.strip_thickness_m;
    SceneRequest request;
    request.shape = RINGJUMP_SOURCE_DIR "/results/self-contact-cup.json";
    const Scene scene = make_scene(request, PhysicalConstants{});
    RunOptions off;
    off.self_contact = false;
    const Outcome crossed = simulate(scene, off);
    EXPECT_TRUE(crossed.self_contact);
    EXPECT_LT(crossed.min_self_clearance_m, -0.9 * t);
    const Outcome held = simulate(scene, RunOptions{});
    EXPECT_TRUE(held.self_contact);
    EXPECT_GT(held.min_self_clearance_m, -0.05 * t);  // measured -1.3 um
    EXPECT_GT(held.dissipated.self_contact_J, 0.0);
    EXPECT_LT(std::abs(held.max_energy_residual), 1e-3);
    RunOptions full;
    full.full = true;
    const Outcome slow = simulate(scene, full);
    EXPECT_NEAR(held.apex_height_m, slow.apex_height_m, 1e-9 * slow.apex_height_m);
    EXPECT_EQ(held.self_contact, slow.self_contact);
    EXPECT_EQ(held.min_self_clearance_m, slow.min_self_clearance_m);  // met at the push-off
}

// The stable step counts the self-contact's element, whose pair is as light as m / 2: on an
// undamped ground it is sqrt(2 m / k), below the ground's own 2 sqrt(m / k).
TEST(SelfContact, StableStepEstimateCountsThePairsLighterMass) {
    PhysicalConstants c;
    c.ground_stiffness_N_per_m = 1e9;
    c.ground_damping_Ns_per_m = 0;
    const Model model = make_model(c, 64);
    EXPECT_NEAR(estimate_stable_step(model), std::sqrt(2 * model.particle_mass_kg / model.k_ground),
                1e-12 * estimate_stable_step(model));
}

// A fine ring's own curvature is no contact, however far the reach: a circle of 1024 particles
// (edges 0.31 mm, twice the strip's thickness) has each particle 0.61 mm from the segment after
// next, within a reach of 1 mm, but the strip between them is too short to fold back at that
// distance (a half-turn of that diameter). A real fold at that distance, two strands 0.6 mm apart,
// is still found.
TEST(SelfContact, AFineRingsOwnCurvatureIsNoPair) {
    const Model model = testing::paper_model(1024);
    const Points circle = oval_shape(model, 0.0);
    const double t = model.constants.strip_thickness_m;
    EXPECT_TRUE(near_self_pairs(circle, t, 1e-3).empty());
    // Two straight strands facing each other 0.6 mm apart, joined by half-circles far away.
    const int n = 400;
    Points hairpin(2, n);
    const double length = 0.1, gap = 0.6e-3;
    for (int j = 0; j < n / 2; ++j) {
        hairpin.col(j) = Eigen::Vector2d(length * j / (n / 2), 0.0);
        hairpin.col(n - 1 - j) = Eigen::Vector2d(length * j / (n / 2), gap);
    }
    const std::vector<SelfContactPair> pairs = near_self_pairs(hairpin, t, 1e-3);
    ASSERT_FALSE(pairs.empty());
    for (const SelfContactPair& pair : pairs) EXPECT_NEAR(pair.distance_m, gap, 1e-9);
}

}  // namespace
}  // namespace ringjump
