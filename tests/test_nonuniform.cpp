// Non-uniform rings (model.hpp's segments and payloads): the discretisation by hand, the flight
// skip's bound for any masses, the mechanics with unequal masses (momenta, energy), agreement with
// the uniform ring and with the full run, and strict reading.
#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/optim/search/objective.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump {
namespace {

// A ring with a battery: a 2 g payload at 0.3 of the circumference, a stiff, heavy stretch (an
// actuator) from 0.6 to 0.7, and a softer, lighter one across particle 0.
PhysicalConstants battery_ring() {
    PhysicalConstants c;
    c.payloads = {{0.3, 0.002}};
    c.segments = {{0.6, 0.7, 5.0, 2.0, 3.0}, {0.95, 0.05, 0.5, 1.0, 0.5}};
    return c;
}

Outcome jump(const PhysicalConstants& constants, bool full) {
    SceneRequest request;
    request.shape = "dish";
    request.level = 3;
    RunOptions run;
    run.full = full;
    const Outcome outcome = simulate(make_scene(request, constants), run);
    EXPECT_EQ(outcome.status, RunStatus::ok) << outcome.message;
    return outcome;
}

TEST(Nonuniform, SegmentsAndPayloadsDiscretisedByHand) {
    // N = 8: particle j holds the arc [(j - 1/2) / 8, (j + 1/2) / 8].
    PhysicalConstants c;
    c.segments = {
        {1.5 / 8, 3.5 / 8, 4.0, 2.0, 3.0},   // exactly particles 2 and 3
        {5.75 / 8, 6.25 / 8, 4.0, 2.0, 3.0},  // half of particle 6's arc
        {7.5 / 8, 0.5 / 8, 1.0, 1.0, 2.0},   // particle 0's, across the start
    };
    c.payloads = {{0.25 / 8, 0.001}};  // a quarter of the way from particle 0 to 1
    const Model model = make_model(c, 8);
    const double m = c.mass_kg / 8, k = model.k_bend, b = model.b_bend;
    EXPECT_FALSE(model.uniform);
    EXPECT_DOUBLE_EQ(model.mass_kg(0), 2 * m + 0.75e-3);
    EXPECT_DOUBLE_EQ(model.mass_kg(1), m + 0.25e-3);
    EXPECT_DOUBLE_EQ(model.mass_kg(2), 3 * m);
    EXPECT_DOUBLE_EQ(model.mass_kg(3), 3 * m);
    EXPECT_DOUBLE_EQ(model.mass_kg(4), m);
    EXPECT_DOUBLE_EQ(model.mass_kg(6), 2 * m);  // half its arc three times as heavy
    EXPECT_DOUBLE_EQ(model.total_mass(), c.mass_kg + 6 * m + 1e-3);  // 2 + 2 + 1 + 1 extra strip masses
    EXPECT_DOUBLE_EQ(model.joint_k_bend(2), 4 * k);
    EXPECT_DOUBLE_EQ(model.joint_b_bend(3), 2 * b);
    // Half the arc four times as stiff: compliances add, 1/2 + 1/8 of the strip's.
    EXPECT_DOUBLE_EQ(model.joint_k_bend(6), k / 0.625);
    EXPECT_DOUBLE_EQ(model.joint_b_bend(6), b / 0.75);
    EXPECT_DOUBLE_EQ(model.joint_k_bend(0), k);
    EXPECT_DOUBLE_EQ(model.joint_k_bend(5), k);
    // The payload's moment about particle 0 is kept: 0.25 e-3 kg at one edge.
    EXPECT_DOUBLE_EQ((model.mass_kg(1) - m) * 1.0, 0.25 * 1e-3);
}

TEST(Nonuniform, TheFlightSkipsBoundHoldsForAnyMasses) {
    // Uniform: L/4 exactly, as the uniform ring always had.
    const Model uniform = make_model(PhysicalConstants{}, 64);
    EXPECT_EQ(uniform.clear_height_m, 0.25 * uniform.circumference_m);
    // A payload P on particle 32 of a strip of mass M: with the lowest point at particle 0, the
    // strip's centre is at most L/4 up and the payload L/2, so (M L/4 + P L/2) / (M + P), and no
    // other lowest point gives more. It is reached by the ring folded flat and held upright.
    PhysicalConstants c;
    c.payloads = {{0.5, 0.003}};
    const Model model = make_model(c, 64);
    const double L = model.circumference_m;
    EXPECT_NEAR(model.clear_height_m, (c.mass_kg * L / 4 + 0.003 * L / 2) / (c.mass_kg + 0.003),
                1e-15);
    EXPECT_GT(model.clear_height_m, 0.25 * L);  // the uniform bound would let the skip be wrong
    // Every built shape of this ring holds its centre of gravity below the bound.
    for (const char* preset : {"cap", "cup", "peanut", "dish"}) {
        SceneRequest request;
        request.shape = preset;
        request.level = 3;
        const Scene scene = make_scene(request, c);
        const Points& x = scene.initial_position;
        EXPECT_LT(centre_of_gravity(x, model.unequal_masses()).y() - x.row(1).minCoeff(),
                  model.clear_height_m) << preset;
    }
}

// An undamped ring with unequal masses in free flight, spinning: the momenta follow gravity
// alone and the energy keeps, only if every stage moves each particle by its own mass.
struct Flight {
    double momentum_x_error = 0, momentum_y_error = 0, spin_error = 0;  // relative
    double worst_ledger_J = 0, worst_energy_J = 0, lowest_m = 0, dissipated_J = 0;
};

Flight fly_battery_ring(double dt) {
    PhysicalConstants c = battery_ring();
    c.bend_damping_Nm2s = 0;
    const Model model = make_model(c, 64);
    const Eigen::VectorXd& m = model.mass_kg;
    RingState state;
    state.position = oval_shape(model, 0.05);
    state.position.row(1).array() += 1.0;
    const Eigen::Vector2d centre = centre_of_gravity(state.position, &m);
    state.velocity.resize(2, 64);
    for (int j = 0; j < 64; ++j) {
        const Eigen::Vector2d r = state.position.col(j) - centre;
        state.velocity.col(j) = Eigen::Vector2d(0.3, 2.0) + 5.0 * Eigen::Vector2d(-r.y(), r.x());
    }
    auto momentum = [&] { return Eigen::Vector2d(state.velocity * m); };
    auto angular = [&] {
        const Eigen::Vector2d c0 = centre_of_gravity(state.position, &m);
        const Eigen::Vector2d v0 = centre_of_gravity(state.velocity, &m);
        double l = 0;
        for (int j = 0; j < 64; ++j) {
            const Eigen::Vector2d r = state.position.col(j) - c0, u = state.velocity.col(j) - v0;
            l += m(j) * (r.x() * u.y() - r.y() * u.x());
        }
        return l;
    };
    Integrator integrator;
    integrator.start(model, dt, state);
    const Eigen::Vector2d p0 = momentum();
    const double l0 = angular(), e0 = state_energy(model, state).total();
    Flight f;
    double ledger_start = 0;
    const int steps = static_cast<int>(std::lround(0.05 / dt));
    for (int n = 1; n <= steps; ++n) {
        integrator.step(model, dt, state);
        f.worst_energy_J = std::max(f.worst_energy_J, std::abs(state_energy(model, state).total() - e0));
        const Ledger& ledger = state.ledger;
        if (n == 1) ledger_start = ledger.energy_J;
        f.worst_ledger_J = std::max(f.worst_ledger_J, std::abs(ledger.energy_J - ledger.constraint_work_J - ledger_start));
    }
    const Eigen::Vector2d p = momentum();
    f.momentum_x_error = std::abs(p.x() - p0.x()) / std::abs(p0.x());
    f.momentum_y_error = std::abs(p.y() - (p0.y() - model.weight_N() * state.time_s)) / std::abs(p0.y());
    f.spin_error = std::abs(angular() - l0) / std::abs(l0);
    f.lowest_m = state.position.row(1).minCoeff();
    f.dissipated_J = state.ledger.dissipated.total();
    return f;
}

TEST(Nonuniform, FreeFlightKeepsMomentaAndEnergyWithUnequalMasses) {
    const Flight coarse = fly_battery_ring(1e-5), fine = fly_battery_ring(5e-6);
    ASSERT_GT(coarse.lowest_m, 0.1);  // no ground in this test
    EXPECT_EQ(coarse.dissipated_J, 0.0);
    // To the rounding of 5000 steps, as the uniform ring's (test_integrator.cpp).
    EXPECT_LT(coarse.momentum_x_error, 1e-12);
    EXPECT_LT(coarse.momentum_y_error, 1e-12);
    EXPECT_LT(coarse.spin_error, 1e-12);
    // The ledger's energy keeps up to the O(dt^2) error of the nonlinear bending springs (a
    // quarter at half the step), and the whole-step energy oscillates with Verlet's error,
    // bounded, of order (omega dt)^2 (measured 9.8e-7 J and 1.9e-5 J at 1e-5 s, 0.05 J stored).
    EXPECT_NEAR(coarse.worst_ledger_J / fine.worst_ledger_J, 4.0, 0.6);
    EXPECT_LT(coarse.worst_energy_J, 1e-3 * 0.05);
}

TEST(Nonuniform, StoredEnergyIsEachTurningsOwn) {
    const Model model = make_model(battery_ring(), 64);
    SceneRequest request;
    request.shape = "dish";
    request.level = 3;
    const Scene scene = make_scene(request, battery_ring());
    const Eigen::VectorXd theta = turning_angles(scene.initial_position).array() - model.rest_turning_rad;
    double by_hand = 0;
    for (int j = 0; j < 64; ++j) by_hand += 0.5 * model.joint_k_bend(j) * theta(j) * theta(j);
    EXPECT_NEAR(by_hand, 0.1163, 1e-9);
    EXPECT_NEAR(bending_energy(scene.model, scene.initial_position), by_hand, 1e-15);
    // The same profile on the uniform ring: the stiff stretch takes more of the energy, so the
    // shape bends less there.
    const Scene plain = make_scene(request, PhysicalConstants{});
    const Eigen::VectorXd plain_theta = turning_angles(plain.initial_position).array() - model.rest_turning_rad;
    const int in_actuator = 41;  // 0.64 of 64
    EXPECT_NE(theta(in_actuator), plain_theta(in_actuator));
}

TEST(Nonuniform, StretchesOfTheStripsOwnFactorsAreTheUniformRing) {
    PhysicalConstants c;
    c.segments = {{0.2, 0.35, 1.0, 1.0, 1.0}};
    const Outcome general = jump(c, false), uniform = jump(PhysicalConstants{}, false);
    EXPECT_FALSE(general.uniform_ring);
    EXPECT_NEAR(general.apex_height_m, uniform.apex_height_m, 1e-12 * uniform.apex_height_m);
    EXPECT_EQ(general.steps, uniform.steps);
}

TEST(Nonuniform, FastPathsAgreeWithTheFullRunAndTheLedgerCloses) {
    const Outcome fast = jump(battery_ring(), false), full = jump(battery_ring(), true);
    EXPECT_NEAR(fast.apex_height_m, full.apex_height_m, 1e-6 * full.apex_height_m);
    EXPECT_LT(fast.max_energy_residual, 1e-3);
    EXPECT_LT(full.max_energy_residual, 1e-3);
    EXPECT_NEAR(fast.ring_mass_kg, 0.0046 * (1 + 0.1 * (3 - 1) + 0.1 * (0.5 - 1)) + 0.002, 1e-15);
    // The heavier ring jumps lower than the paper's at the same stored energy.
    EXPECT_LT(fast.apex_height_m, jump(PhysicalConstants{}, false).apex_height_m);
}

TEST(Nonuniform, ASymmetricRingJumpsStraightUp) {
    // The servo and battery opposite particle 0 keep the presets' mirror symmetry.
    const PhysicalConstants servo = apply_ring(read_ring_argument("ring-paper-servo-battery"), {}, "test");
    for (const char* preset : {"cap", "dish"}) {
        SceneRequest request;
        request.shape = preset;
        request.level = 3;
        const Outcome o = simulate(make_scene(request, servo), RunOptions{});
        ASSERT_EQ(o.status, RunStatus::ok) << o.message;
        EXPECT_LT(std::abs(o.horizontal_displacement_m), 1e-9) << preset;
        EXPECT_LT(std::abs(o.takeoff_spin_rad_per_s), 1e-6) << preset;
    }
}

TEST(Nonuniform, TheOptimiserExploresWithinAStiffStretchsStableStep) {
    // The exploration step is the uniform strip's; four times the rigidity halves the bending
    // spring's stable step, and the exploration's with it (without, a third of the runs of
    // `optimize --ring ring-paper-servo-battery` went unstable).
    optim::ShapeObjective objective;
    objective.explore_dt_s = 1e-4;
    objective.model = make_model(PhysicalConstants{}, 64);
    EXPECT_EQ(*objective.exploring().run.dt_s, 1e-4);
    objective.model = make_model(apply_ring(read_ring_argument("ring-paper-servo-battery"), {}, "test"), 64);
    EXPECT_NEAR(*objective.exploring().run.dt_s, 0.5e-4, 1e-12);
}

TEST(Nonuniform, ReadStrictlyAndWrittenBack) {
    const nlohmann::json good = nlohmann::json::parse(R"({"preset": "paper",
        "segments": [{"from": 0.45, "to": 0.55, "rigidity_factor": 4, "mass_factor": 2,
                      "description": "an actuator"}],
        "payloads": [{"at": 0.5, "mass_kg": 0.002}]})");
    const RingDescription ring = parse_ring(good, "good.json");
    ASSERT_TRUE(ring.segments && ring.payloads);
    EXPECT_EQ(ring.segments->at(0).rigidity_factor, 4);
    EXPECT_EQ(ring.segments->at(0).damping_factor, 1);
    const RingDescription again = parse_ring(nlohmann::json::parse(ring_json(ring).dump()), "again");
    EXPECT_EQ(again.segments->at(0).mass_factor, 2);
    EXPECT_EQ(again.payloads->at(0).mass_kg, 0.002);
    EXPECT_FALSE(is_paper_ring(apply_ring(ring, {}, "test")));

    auto error_of = [](const char* text) {
        try {
            (void)parse_ring(nlohmann::json::parse(text), "bad.json");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    auto expect_error = [&](const char* text, const char* needle) {
        const std::string message = error_of(text);
        EXPECT_NE(message.find(needle), std::string::npos) << text << " -> " << message;
        EXPECT_NE(message.find("bad.json"), std::string::npos) << message;
    };
    expect_error(R"({"segments": [{"from": 0.1, "to": 0.3}, {"from": 0.2, "to": 0.4}]})", "overlap");
    expect_error(R"({"segments": [{"from": 0.9, "to": 0.1}, {"from": 0.05, "to": 0.2}]})", "overlap");
    // Segments that touch are not overlapping, however the sum of an arc rounds.
    EXPECT_NO_THROW((void)parse_ring(nlohmann::json::parse(
        R"({"segments": [{"from": 0.2, "to": 0.3}, {"from": 0.3, "to": 0.4}, {"from": 0.9, "to": 0.2}]})"), "touching"));
    expect_error(R"({"segments": [{"from": 0.3, "to": 0.3}]})", "segments[0].to");
    expect_error(R"({"segments": [{"from": 1.5, "to": 0.3}]})", "segments[0].from");
    expect_error(R"({"segments": [{"from": 0.1, "to": 0.3, "rigidity_factor": 0}]})", "rigidity_factor");
    expect_error(R"({"segments": [{"from": 0.1, "to": 0.3, "mass": 2}]})", "ring.segments[0].mass");
    expect_error(R"({"segments": [{"to": 0.3}]})", "from");
    expect_error(R"({"segments": {"from": 0.1, "to": 0.3}})", "ring.segments");
    expect_error(R"({"payloads": [{"at": 0.5, "mass_kg": -0.001}]})", "payloads[0].mass_kg");
    expect_error(R"({"payloads": [{"at": 0.5}]})", "mass_kg");
}


TEST(Nonuniform, DefaultStepReadsTheMeanDampingTime) {
    // Half the ring damped a tenth as much: its turnings' damping times tau = b / k average
    // 0.55 of the strip's, and the light-damping rule holds dt at 1/8 of that mean.
    PhysicalConstants c;
    c.segments = {{0.0, 0.5, 1.0, 0.1, 1.0}};
    const Model half = make_model(c, 64);
    const Eigen::ArrayXd tau = half.joint_b_bend.array() / half.joint_k_bend.array();
    const Model strip = make_model(PhysicalConstants{}, 64);
    const double strip_tau = strip.b_bend / strip.k_bend;
    EXPECT_NEAR(tau.mean(), 0.55 * strip_tau, 0.02 * strip_tau);
    EXPECT_DOUBLE_EQ(default_time_step(half), kBendingDampingShare * tau.mean());
    // A servo four times as stiff over a tenth (ring-paper-servo-battery): its own turnings have
    // a quarter of the strip's tau, the mean 0.93 of it, inside the share: the default step.
    PhysicalConstants servo;
    servo.segments = {{0.45, 0.55, 4.0, 1.0, 1.0}};
    servo.payloads = {{0.5, 0.002}};
    EXPECT_EQ(default_time_step(make_model(servo, 64)), kDefaultTimeStep_s);
}

}  // namespace
}  // namespace ringjump
