#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/scenes/stress.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;
using testing::rotated;

constexpr double kLevel2_J = 7.93e-2;

Scene oval_scene(double energy_J, int particles = 64) {
    const Model model = paper_model(particles);
    return {model, oval_shape(model, energy_J)};
}

TEST(Simulate, CircleAtRestOnTheGroundStaysAtRest) {
    // The circle resting on an edge (two particles), the stable way for a polygon to lie. It is
    // not in equilibrium under its own weight: it sags (about a millimetre) and vibrates in its
    // second mode, which the dampers slowly take away. What must not happen: the ring creeping
    // or rolling sideways, the supports sliding, energy appearing.
    const Model model = paper_model(64);
    Points circle = rotated(oval_shape(model, 0.0), kPi / 64);
    place_on_ground(circle);
    RingState state{circle, Points::Zero(2, 64), 0.0};
    const double dt = 1e-5;
    Integrator integrator;
    integrator.start(model, dt, state);
    int left = 0, right = 0;  // the two supports
    circle.row(1).minCoeff(&left);
    right = (left + 1) % 64;
    if (circle(1, right) > 1e-12) right = (left + 63) % 64;
    const double left_x = circle(0, left), right_x = circle(0, right);
    const double start_energy = state_energy(model, state).total();

    double ledger_start = 0, worst_ledger = 0, worst_gain = 0, worst_slide = 0, worst_cog = 0;
    double early_kinetic = 0, late_kinetic = 0;
    for (int n = 1; n <= 100000; ++n) {
        integrator.step(model, dt, state);
        const Ledger& ledger = state.ledger;
        if (n == 1) ledger_start = ledger.energy_J;
        worst_ledger = std::max(worst_ledger, std::abs(ledger.energy_J + ledger.dissipated.total() -
                                                       ledger.constraint_work_J - ledger_start));
        const StateEnergy energy = state_energy(model, state);
        worst_gain = std::max(worst_gain, energy.total() - start_energy);
        worst_slide = std::max({worst_slide, std::abs(state.position(0, left) - left_x),
                                std::abs(state.position(0, right) - right_x)});
        worst_cog = std::max(worst_cog, std::abs(centre_of_gravity(state.position).x()));
        if (n <= 10000) early_kinetic = std::max(early_kinetic, energy.kinetic_J);
        if (n > 90000) late_kinetic = std::max(late_kinetic, energy.kinetic_J);
    }
    EXPECT_LT(worst_slide, 1e-12);  // the supports stick
    EXPECT_LT(worst_cog, 1e-12);    // no creep, no roll
    EXPECT_LE(worst_gain, 1e-12);   // never more energy than at release
    EXPECT_LT(worst_ledger, 1e-9);  // and the ledger accounts for what went (of ~0.5 mJ)
    EXPECT_GT(early_kinetic, 1e-7);  // it did sag and vibrate ...
    EXPECT_LT(late_kinetic, 0.1 * early_kinetic);  // ... and is settling
    EXPECT_GT(state.position.row(1).minCoeff(), -1e-6);  // resting on the ground, not in it
}

TEST(Simulate, EnergyBalanceClosesOnAJump) {
    // The whole jump, release to apex, step by step. What the ledger cannot account for is the
    // trapezoidal error of the bending springs: second order in the step.
    RunOptions full;
    full.full = true;
    full.dt_s = 1e-5;
    const Outcome r = simulate(oval_scene(kLevel2_J), full);
    RunOptions finer = full;
    finer.dt_s = 5e-6;
    const Outcome fine = simulate(oval_scene(kLevel2_J), finer);
    ASSERT_EQ(r.status, RunStatus::ok) << r.message;
    ASSERT_EQ(fine.status, RunStatus::ok) << fine.message;
    ASSERT_TRUE(r.took_off);
    EXPECT_GT(r.apex_height_m, 0.5);
    // Every joule stored is held, or was dissipated by a damper or friction, to 5e-6 of dU
    // (measured 3.1e-6), and a quarter of that at half the step.
    EXPECT_LT(std::abs(r.energy_residual), 5e-6);
    EXPECT_GT(std::abs(r.energy_residual) / std::abs(fine.energy_residual), 3.5);
    EXPECT_LT(std::abs(r.max_energy_residual), 5e-6);
    // What the discrete edge constraints did is measured and small.
    EXPECT_LT(std::abs(r.energy_error), 1e-4);
    // Sanity of the parts: the dampers and friction all took something, and the energies held
    // at the end plus what was dissipated is what was there at release.
    EXPECT_GT(r.dissipated.bending_damper_J, 0);
    EXPECT_GT(r.dissipated.ground_damper_J, 0);
    EXPECT_GT(r.dissipated.friction_J, 0);
    EXPECT_NEAR(r.conversion,
                paper_model().weight_N() * (r.apex_height_m - r.start_height_m) / kLevel2_J, 1e-12);
}

TEST(Simulate, BallisticApexAgreesWithTheFullFlight) {
    // Skipping the flight is exact: the full run's apex is the highest sample of the same
    // parabola, below its top by at most g dt^2 / 8.
    for (double energy : {4.40e-2, 11.63e-2}) {
        RunOptions full;
        full.full = true;
        const Outcome fast = simulate(oval_scene(energy), RunOptions{});
        const Outcome plain = simulate(oval_scene(energy), full);
        ASSERT_EQ(fast.status, RunStatus::ok);
        ASSERT_EQ(plain.status, RunStatus::ok);
        EXPECT_EQ(fast.stop_reason.rfind("apex from the ballistic flight", 0), 0u) << fast.stop_reason;
        EXPECT_EQ(plain.stop_reason, "apex reached in flight");
        EXPECT_LT(fast.steps * 10, plain.steps);
        EXPECT_NEAR(fast.apex_height_m, plain.apex_height_m, 1e-9 * plain.apex_height_m);
        EXPECT_NEAR(fast.apex_time_s, plain.apex_time_s, 1e-5);
        EXPECT_EQ(fast.takeoff_time_s, plain.takeoff_time_s);
        EXPECT_EQ(fast.ground_impulse_Ns, plain.ground_impulse_Ns);
    }
}

// The flight look-ahead is a shortcut to the same answer: with it and without it, the apex,
// take-off and impulse agree, on the paper's scenes (the dish at level 3 leaves the ground for a
// moment at 4 ms and lands again: the look-ahead must see that) and on random shapes and
// constants of the stress suite.
TEST(Simulate, FlightLookAheadAgreesWithTheStepByStepFlight) {
    auto expect_same = [](const Scene& scene, const RunOptions& options, const std::string& what) {
        RunOptions plain = options;
        plain.look_ahead = false;
        const Outcome fast = simulate(scene, options), slow = simulate(scene, plain);
        EXPECT_EQ(fast.status, slow.status) << what;
        EXPECT_NEAR(fast.apex_height_m, slow.apex_height_m, 1e-12 * slow.apex_height_m) << what;
        EXPECT_EQ(fast.took_off, slow.took_off) << what;
        EXPECT_EQ(fast.takeoff_time_s, slow.takeoff_time_s) << what;
        EXPECT_EQ(fast.ground_impulse_Ns, slow.ground_impulse_Ns) << what;
        EXPECT_EQ(slow.look_ahead_steps, 0) << what;
        return fast.stop_reason.find("look-ahead") != std::string::npos;
    };
    int taken = 0;
    for (const char* shape : {"cap", "cup", "peanut", "dish"}) {
        SceneRequest request;
        request.shape = shape;
        request.level = 3;
        taken += expect_same(make_scene(request, PhysicalConstants{}), RunOptions{}, shape);
    }
    EXPECT_EQ(taken, 4);  // every paper scene at level 3 gets its apex from the look-ahead
    // Low jumps, whose centre of gravity never rises above L/4: their flight's apex need not be
    // the run's (the ring lands and may jump again), so the look-ahead is not tried and the run
    // is the plain one.
    for (const double energy : {1e-3, 1.5e-3}) {
        const Scene low = oval_scene(energy);
        const std::string what = "the oval at " + std::to_string(energy) + " J";
        RunOptions plain;
        plain.look_ahead = false;
        ASSERT_LT(simulate(low, plain).apex_height_m, 0.25 * low.model.circumference_m) << what;
        EXPECT_FALSE(expect_same(low, RunOptions{}, what)) << what;
    }
    // A hop before the jump: the cap at level 2 on a ring twice as damped as the fit's leaves the
    // ground at 0.2 ms for a 30 mm hop, lands, and jumps 357 mm at 13.5 ms. Taking the hop's apex
    // (as a look-ahead that accepted any apex clear of the ground did) reported 30 mm.
    {
        PhysicalConstants damped;
        set_constant(damped, "b_bend", 1.3e-4);
        ShapeProblem cap = preset_problem("cap");
        for (CurvatureProfile::Bump& b : cap.spec.profile.bumps) b.width = 0.05;
        SceneRequest request;
        request.shape = "cap";
        request.level = 2;
        const Scene hop = make_scene(cap, request, damped);
        expect_same(hop, RunOptions{}, "the cap that hops first");
        EXPECT_GT(simulate(hop, RunOptions{}).apex_height_m, 0.3);
    }
    std::mt19937 random(5);
    for (int i = 0; i < 8; ++i) {
        const StressCase c = random_stress_case(random, 32);
        const Model model = make_model(c.constants, c.particles);
        const ShapeResult shape = build_shape(model, c.shape);
        if (!shape.validity.valid()) continue;
        taken += expect_same({model, shape.position}, c.options, c.describe());
    }
    EXPECT_GE(taken, 6);
    // Non-uniform rings too: their own clear height bounds the skip.
    std::mt19937 mixed(6);
    int compared = 0, skipped = 0;
    for (int i = 0; i < 40; ++i) {
        const StressCase c = random_stress_case(mixed, 32, true);
        if (c.constants.uniform()) continue;
        const Model model = make_model(c.constants, c.particles);
        const ShapeResult shape = build_shape(model, c.shape);
        if (!shape.validity.valid()) continue;
        ++compared;
        skipped += expect_same({model, shape.position}, c.options, c.describe());
    }
    EXPECT_GE(compared, 8);
    EXPECT_GE(skipped, 1) << compared << " compared";
}

// The look-ahead's promise is a flight with every particle kLookAheadMargin_m clear of the
// ground, the margin covering what its coarser step may miss. A case of the stress suite (a soft,
// nearly undamped ground, N = 32) leaves the ground with every particle above the margin, rising
// on a parabola that passes L/4; its vibration then brings a particle back to within 0.9 mm of
// the ground before its centre of gravity passes L/4, without touching (found by a search over
// the paper's shapes at many energies and 150 stress cases: the only two such flights). The
// look-ahead must refuse that flight (the run goes on step by step) and the answer stay that of
// the plain run.
TEST(Simulate, FlightLookAheadRefusesAFlightThatComesWithinItsMargin) {
    std::mt19937 random(11);
    StressCase c = random_stress_case(random, 32);
    for (int i = 0; i < 132; ++i) c = random_stress_case(random, 32);
    const Model model = make_model(c.constants, c.particles);
    const ShapeResult shape = build_shape(model, c.shape);
    ASSERT_TRUE(shape.validity.valid()) << c.describe();
    const Scene scene{model, shape.position};
    const double quarter = 0.25 * model.circumference_m;

    // The premise, from the recorded full run: a flight the look-ahead is tried on (in flight,
    // rising above L/4 on its parabola, every particle above the margin, after a contact) that
    // comes within the margin before the centre of gravity passes L/4, with no contact.
    RunOptions full = c.options;
    full.full = true;
    full.record_every = 1;
    Recording recording;
    ASSERT_EQ(simulate(scene, full, &recording).status, RunStatus::ok);
    std::size_t tried = 0;
    bool touched = false;
    for (std::size_t i = 0; i < recording.series.size() && tried == 0; ++i) {
        const auto& row = recording.series[i];
        const double parabola_apex = row.cog_height_m + row.cog_velocity_m_per_s * row.cog_velocity_m_per_s / (2 * 9.81);
        if (row.contacts > 0) touched = true;
        else if (touched && row.cog_velocity_m_per_s > 0 && parabola_apex > quarter &&
                 recording.frames[i].row(1).minCoeff() > kLookAheadMargin_m)
            tried = i;
    }
    ASSERT_GT(tried, 0u);
    double lowest = 1;
    for (std::size_t i = tried; i < recording.series.size(); ++i) {
        ASSERT_EQ(recording.series[i].contacts, 0) << "lands before passing L/4 at " << i;
        if (recording.series[i].cog_height_m > quarter) break;
        lowest = std::min(lowest, recording.frames[i].row(1).minCoeff());
    }
    ASSERT_GT(lowest, 0.0);
    ASSERT_LT(lowest, kLookAheadMargin_m);

    RunOptions plain = c.options;
    plain.look_ahead = false;
    const Outcome fast = simulate(scene, c.options), slow = simulate(scene, plain);
    ASSERT_EQ(fast.status, RunStatus::ok);
    EXPECT_GT(fast.look_ahead_steps, 0);  // it was tried
    EXPECT_EQ(fast.stop_reason.find("look-ahead"), std::string::npos) << fast.stop_reason;
    EXPECT_NEAR(fast.apex_height_m, slow.apex_height_m, 1e-12 * slow.apex_height_m);
}

// Where it lands. A left-right symmetric shape jumps straight up without spin; the mirror image
// of an asymmetric shape (its profile's sines negated) lands as far the other way, leaning and
// spinning the other way; and the shortcut's landing is the plain flight's.
TEST(Simulate, AMirroredShapeJumpsAsFarTheOtherWay) {
    SceneRequest dish;
    dish.shape = "dish";
    dish.level = 2;
    const Outcome straight = simulate(make_scene(dish, PhysicalConstants{}), RunOptions{});
    ASSERT_TRUE(straight.took_off);
    EXPECT_NEAR(straight.horizontal_displacement_m, 0, 1e-9);
    EXPECT_NEAR(straight.takeoff_angle_deg, 0, 1e-9);
    EXPECT_NEAR(straight.takeoff_spin_rad_per_s, 0, 1e-9);

    auto jump = [](double sine, bool full) {
        ShapeProblem p;
        p.spec.profile.basis = CurvatureProfile::Basis::fourier;
        p.spec.profile.cosines = {-1, 0.2};
        p.spec.profile.sines = {sine, 0.1 * sine / 0.15};
        SceneRequest r;
        r.shape = "asymmetric";
        r.level = 2;
        RunOptions run;
        run.full = full;
        return simulate(make_scene(p, r, PhysicalConstants{}), run);
    };
    const Outcome right = jump(0.15, false), left = jump(-0.15, false), plain = jump(0.15, true);
    ASSERT_TRUE(right.took_off && left.took_off);
    EXPECT_GT(std::abs(right.horizontal_displacement_m), 0.01);  // it does jump sideways
    EXPECT_GT(std::abs(right.takeoff_spin_rad_per_s), 0.1);
    EXPECT_NEAR(left.apex_height_m, right.apex_height_m, 1e-9 * right.apex_height_m);
    EXPECT_NEAR(left.horizontal_displacement_m, -right.horizontal_displacement_m, 1e-9);
    EXPECT_NEAR(left.takeoff_angle_deg, -right.takeoff_angle_deg, 1e-9);
    EXPECT_NEAR(left.takeoff_spin_rad_per_s, -right.takeoff_spin_rad_per_s, 1e-9);
    // The plain run steps to its apex: the same take-off, and x within a step's travel.
    EXPECT_EQ(plain.takeoff_angle_deg, right.takeoff_angle_deg);
    EXPECT_EQ(plain.takeoff_spin_rad_per_s, right.takeoff_spin_rad_per_s);
    const double vx = std::tan(right.takeoff_angle_deg * kPi / 180) * 5;  // a bound: |v| < 5 m/s
    EXPECT_NEAR(plain.horizontal_displacement_m, right.horizontal_displacement_m, std::abs(vx) * plain.dt_s + 1e-12);
}

TEST(Simulate, SymmetricShapeStaysSymmetric) {
    // The oval is symmetric about the vertical through particle 0: j <-> N - j.
    Recording recording;
    RunOptions options;
    options.record_every = 50;
    options.full = true;  // through the flight as well
    const Outcome r = simulate(oval_scene(kLevel2_J), options, &recording);
    ASSERT_EQ(r.status, RunStatus::ok);
    ASSERT_GT(recording.frames.size(), 100u);
    double worst = 0;
    for (const Points& x : recording.frames)
        for (int j = 1; j < 64; ++j) {
            worst = std::max(worst, std::abs(x(0, j) + x(0, 64 - j) - 2 * x.row(0).mean()));
            worst = std::max(worst, std::abs(x(1, j) - x(1, 64 - j)));
        }
    EXPECT_LT(worst, 1e-9);
}

TEST(Simulate, ApexConvergesAsTheStepIsHalved) {
    // The apex converges at first order or better (the implicit stage is backward Euler; on
    // this scene the smooth parts dominate at fine steps). Errors against a run at 1.25e-6 s.
    auto apex = [](double dt) {
        RunOptions options;
        options.dt_s = dt;
        const Outcome r = simulate(oval_scene(kLevel2_J), options);
        EXPECT_EQ(r.status, RunStatus::ok);
        return r.apex_height_m;
    };
    const double reference = apex(1.25e-6);
    const double e20 = std::abs(apex(2e-5) - reference), e10 = std::abs(apex(1e-5) - reference),
                 e5 = std::abs(apex(5e-6) - reference);
    EXPECT_GT(e20 / e10, 1.6);
    EXPECT_GT(e10 / e5, 1.6);
    const double order = std::log2(e20 / e5) / 2;
    EXPECT_GT(order, 0.8);
    EXPECT_LT(std::abs(apex(kDefaultTimeStep_s) - reference) / reference, 1e-3);
}

TEST(Simulate, DefaultStepFollowsTheDampingOfTheFastestModes) {
    // At the paper's constants both fast modes are well damped: the default step.
    EXPECT_EQ(default_time_step(paper_model()), kDefaultTimeStep_s);
    // A particle on the ground: omega = sqrt(k / m), zeta = b / (2 sqrt(k m)), by hand.
    PhysicalConstants light;
    light.ground_damping_Ns_per_m = 10;
    const Model ground = make_model(light, 64);
    const double omega = std::sqrt(ground.k_ground / ground.particle_mass_kg);
    const double zeta = 0.5 * ground.b_ground / std::sqrt(ground.k_ground * ground.particle_mass_kg);
    ASSERT_GT(kGroundDampingShare * zeta, kGroundBouncePhase);
    ASSERT_LT(kGroundDampingShare * zeta / omega, kDefaultTimeStep_s);
    EXPECT_DOUBLE_EQ(default_time_step(ground), kGroundDampingShare * zeta / omega);
    // b_ground = 10: zeta = 10 / (2 sqrt(1e6 * 7.19e-5)) = 0.59, omega = 1.18e5 rad/s: 3.0e-6 s.
    EXPECT_NEAR(default_time_step(ground), 3.0e-6, 0.05e-6);
    light.ground_damping_Ns_per_m = 0;
    EXPECT_DOUBLE_EQ(default_time_step(make_model(light, 64)), kGroundBouncePhase / omega);
    // Bending: the zig-zag mode, omega_max = 4 sqrt(k_bend / m) / l, damping ratio
    // omega_max b_bend / (2 k_bend); undamped, it is resolved at kUndampedBendingPhase.
    const Model bending = testing::undamped_model();
    const double omega_max =
        4 * std::sqrt(bending.k_bend / bending.particle_mass_kg) / bending.edge_length_m;
    EXPECT_DOUBLE_EQ(default_time_step(bending), kUndampedBendingPhase / omega_max);
    // Lightly damped: backward Euler's numerical damping is dt / tau of the physical in every
    // bending mode, tau = b_bend / k_bend, held at kBendingDampingShare.
    PhysicalConstants lightly_damped;
    set_constant(lightly_damped, "b_bend", 2e-6);  // a tenth of the paper's
    const Model lightly = make_model(lightly_damped, 64);
    const double tau = lightly.b_bend / lightly.k_bend;
    ASSERT_GT(kBendingDampingShare * tau, kUndampedBendingPhase / omega_max);
    EXPECT_DOUBLE_EQ(default_time_step(lightly), kBendingDampingShare * tau);
    // The paper's ring: dt / tau = 1.5e-5 / (2e-5 / 0.1417) = 0.106, inside the share.
    EXPECT_NEAR(kDefaultTimeStep_s * paper_model().k_bend / paper_model().b_bend, 0.106, 1e-3);
}

TEST(Simulate, DefaultStepShortensForAHeavilyDampedRing) {
    // The paper's ring: omega_2 = 6 / sqrt(5) sqrt(R_flex / (rho A)) / R^2 with
    // R_flex = 6.95e-4 N m^2, rho A = 4.6 g / (pi 0.1 m), R = 0.05 m: 233.9 rad/s, by hand.
    const double omega_2 = 6 / std::sqrt(5.0) * std::sqrt(6.95e-4 / (0.0046 / (kPi * 0.1))) / (0.05 * 0.05);
    EXPECT_NEAR(omega_2, 233.9, 0.1);
    PhysicalConstants heavy;
    set_constant(heavy, "b_bend", 1e-3);  // fifty times the paper's
    const Model model = make_model(heavy, 64);
    // The damper has the spring's form: zeta_2 = omega_2 b_bend / (2 k_bend), at any N.
    const double zeta_2 = 0.5 * omega_2 * model.b_bend / model.k_bend;
    EXPECT_NEAR(ovalling_damping_ratio(model), zeta_2, 1e-9 * zeta_2);
    EXPECT_NEAR(ovalling_damping_ratio(make_model(heavy, 128)), zeta_2, 1e-3 * zeta_2);
    EXPECT_NEAR(ovalling_damping_ratio(paper_model()), 0.5 * omega_2 * 2e-5 / 0.1417, 1e-3);
    EXPECT_LT(ovalling_damping_ratio(paper_model()), kDampedRampStart);
    // b_bend = 1e-3 is beyond the ramp: kDampedStepFactor of the default.
    EXPECT_DOUBLE_EQ(default_time_step(model), kDampedStepFactor * kDefaultTimeStep_s);
}

TEST(Simulate, HeavyDampingStepIsALinearRampThenTheGain) {
    const double full = kDefaultTimeStep_s, floor = kDampedStepFactor * kDefaultTimeStep_s;
    EXPECT_DOUBLE_EQ(heavy_damping_step(0.0), full);
    EXPECT_DOUBLE_EQ(heavy_damping_step(kDampedRampStart), full);
    EXPECT_DOUBLE_EQ(heavy_damping_step(kDampedRatio), floor);
    // Halfway up the ramp, halfway down the step: linear in zeta_2.
    EXPECT_NEAR(heavy_damping_step(0.5 * (kDampedRampStart + kDampedRatio)), 0.5 * (full + floor), 1e-18);
    // Continuous at both ends of the ramp.
    EXPECT_NEAR(heavy_damping_step(kDampedRampStart + 1e-9), full, 1e-12);
    EXPECT_NEAR(heavy_damping_step(kDampedRatio + 1e-9), floor, 1e-12);
    // Far beyond, the gain's 1 / (1 + 3 (zeta_2 - 0.1)) is the smaller: at zeta_2 = 3, 1.5e-5 / 9.7.
    EXPECT_DOUBLE_EQ(heavy_damping_step(3.0), full / (1 + kDampedStepGain * (3.0 - kDampedRatio)));
    EXPECT_NEAR(heavy_damping_step(3.0), 1.546e-6, 1e-9);
    // The gain takes over where it meets the floor: 1 + 3 (zeta_2 - 0.1) = 5.
    const double meet = kDampedRatio + (1 / kDampedStepFactor - 1) / kDampedStepGain;
    EXPECT_NEAR(heavy_damping_step(meet - 1e-6), floor, 1e-11);
    EXPECT_LT(heavy_damping_step(meet + 1e-3), floor);
}

// The default step against a run at a tenth of it, for a ring far from the paper's damping: the
// scenes where the plain default step was off by more than 1e-3 (the damping table of
// results/work-precision.md).
double default_step_error(const std::string& shape, int level, const std::string& constant, double value) {
    PhysicalConstants constants;
    set_constant(constants, constant, value);
    const Scene scene = make_scene(SceneRequest{shape, std::nullopt, level, std::nullopt, {}}, constants);
    const Outcome at_default = simulate(scene, RunOptions{});
    RunOptions fine;
    fine.dt_s = default_time_step(scene.model) / 10;
    fine.max_time_s = 1.0;  // every scene's apex is sooner; keeps an elastic ground's reference within the step limit
    const Outcome reference = simulate(scene, fine);
    EXPECT_EQ(at_default.status, RunStatus::ok);
    EXPECT_EQ(reference.status, RunStatus::ok);
    return std::abs(at_default.apex_height_m - reference.apex_height_m) / reference.apex_height_m;
}

TEST(Simulate, DefaultStepIsAccurateOnAHeavilyDampedRing) {
    // b_bend = 1e-3: at the plain default step the cap at level 3 was 1.4e-3 off.
    EXPECT_LT(default_step_error("cap", 3, "b_bend", 1e-3), 1e-3);
}

TEST(Simulate, DefaultStepIsAccurateAtTheTopOfTheHeavyDampingRamp) {
    // b_bend = 1.6e-4 (zeta_2 = 0.13): under the gain alone (1.36e-5 s) the cap at level 1 was
    // 2.6e-3 off, its first-order error 220 times dt.
    EXPECT_LT(default_step_error("cap", 1, "b_bend", 1.6e-4), 1e-3);
}

TEST(Simulate, DefaultStepIsAccurateOnALightlyDampedRing) {
    // b_bend = 4e-6 (a fifth of the paper's): with the numerical damping at half the physical
    // (1.4e-5 s) the cap at level 2 was 1.3e-3 off.
    EXPECT_LT(default_step_error("cap", 2, "b_bend", 4e-6), 1e-3);
}

TEST(Simulate, DefaultStepIsAccurateOnAnUndampedRing) {
    // b_bend = 0: at the zig-zag resolved at omega_max dt = 0.18 the cap at level 2 was 5.6e-3 off.
    EXPECT_LT(default_step_error("cap", 2, "b_bend", 0), 1e-3);
}

TEST(Simulate, DefaultStepIsAccurateOnALightlyDampedGround) {
    // An underdamped ground (b_ground = 10, zeta about 0.6): at the plain default step the
    // cup at level 3 was 1.9e-3 off, at omega dt = zeta (5e-6 s) 1.1e-3.
    EXPECT_LT(default_step_error("cup", 3, "b_ground", 10), 1e-3);
}

TEST(Simulate, DefaultStepIsAccurateOnANearlyElasticGround) {
    // b_ground = 1 (zeta = 0.06): at the bounce resolved at omega dt = 0.18 (1.5e-6 s) the cup
    // at level 3 was 2.9e-3 off.
    EXPECT_LT(default_step_error("cup", 3, "b_ground", 1), 1e-3);
}

TEST(Simulate, ARingThatCannotJumpStopsWithoutTakingOff) {
    // The circle released on a vertex rocks and stays: nothing to jump with.
    const Outcome r = simulate(oval_scene(0.0), RunOptions{});
    ASSERT_EQ(r.status, RunStatus::ok);
    EXPECT_FALSE(r.took_off);
    EXPECT_EQ(r.stop_reason, "the remaining energy cannot lift the ring higher");
}

TEST(Simulate, AStepTooLargeIsReportedAsUnstableWithTheStableStep) {
    // Without bending dampers (which also damp the zig-zag mode), the explicit bending spring
    // is unstable above about 5.5e-5 s.
    const Model model = testing::undamped_model(64);
    RunOptions options;
    options.dt_s = 2e-4;
    const Outcome r = simulate(Scene{model, oval_shape(model, kLevel2_J)}, options);
    EXPECT_EQ(r.status, RunStatus::unstable);
    EXPECT_NE(r.message.find("largest stable step"), std::string::npos) << r.message;
    EXPECT_TRUE(std::isfinite(r.apex_height_m));
}

TEST(Simulate, BadInputIsAnInputError) {
    RunOptions bad_step;
    bad_step.dt_s = -1e-5;
    EXPECT_THROW(simulate(oval_scene(kLevel2_J), bad_step), InputError);
    PhysicalConstants negative;
    negative.ground_stiffness_N_per_m = -1;
    EXPECT_THROW(make_model(negative, 64), InputError);
    PhysicalConstants friction;
    friction.mu_kinetic = 0.8;  // above mu_static
    EXPECT_THROW(make_model(friction, 64), InputError);
    EXPECT_THROW(oval_shape(paper_model(), 0.2), InputError);  // folds onto itself
    EXPECT_THROW(oval_shape(paper_model(), -0.01), InputError);
    Scene sunk = oval_scene(kLevel2_J);
    sunk.initial_position.row(1).array() -= 1e-3;
    EXPECT_THROW(simulate(sunk, RunOptions{}), InputError);
}

}  // namespace
}  // namespace ringjump
