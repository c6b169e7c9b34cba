// The ring description (sim/io/ring.hpp): the paper's ring unchanged, the rigidity from the strip's
// material, strict reading, and the model's scaling laws tested by similarity.
#include <gtest/gtest.h>

#include <cmath>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump {
namespace {

Outcome jump(const PhysicalConstants& constants, double energy_J, double dt_s, double max_time_s = 2.0) {
    SceneRequest request;
    request.shape = "dish";
    request.energy_J = energy_J;
    RunOptions run;
    run.dt_s = dt_s;
    run.max_time_s = max_time_s;
    const Outcome outcome = simulate(make_scene(request, constants), run);
    EXPECT_EQ(outcome.status, RunStatus::ok) << outcome.message;
    return outcome;
}

TEST(Ring, ThePapersRingIsTheDefaultToTheLastBit) {
    const PhysicalConstants paper;
    const PhysicalConstants described = apply_ring(ring_preset("paper"), PhysicalConstants{}, "test");
    EXPECT_EQ(described.diameter_m, paper.diameter_m);
    EXPECT_EQ(described.mass_kg, paper.mass_kg);
    EXPECT_EQ(described.flexural_rigidity_Nm2, paper.flexural_rigidity_Nm2);
    EXPECT_EQ(described.strip_thickness_m, paper.strip_thickness_m);
    EXPECT_EQ(described.yield_strain, paper.yield_strain);
    EXPECT_TRUE(is_paper_ring(described));
    // The per-particle constants as before the ring description: the ground per paper particle
    // scaled by 64 / N, the bending by the edge length.
    for (int particles : {48, 64, 100}) {
        const Model model = make_model(described, particles);
        EXPECT_EQ(model.k_ground, 1e6 * (64.0 / particles));
        EXPECT_EQ(model.b_ground, 1e3 * (64.0 / particles));
        EXPECT_EQ(model.k_bend, 6.95e-4 / (kPi * 0.100 / particles));
    }
    EXPECT_EQ(constant_value(paper, "k_bend"), 6.95e-4 / (kPi * 0.100 / 64.0));
    EXPECT_EQ(constant_value(paper, "b_bend"), 2e-5);
    // A whole jump, through the command line's way of choosing constants.
    const ChosenConstants chosen = choose_constants("", {}, {}, ring_preset("paper"));
    const Outcome a = jump(paper, 0.0793, 1.5e-5), b = jump(chosen.physical, 0.0793, 1.5e-5);
    EXPECT_EQ(a.apex_height_m, b.apex_height_m);
    EXPECT_EQ(a.steps, b.steps);
}

TEST(Ring, RigidityAndYieldFromTheStripsMaterial) {
    RingDescription ring;
    ring.youngs_modulus_Pa = 2e11;
    ring.width_m = 0.012;
    ring.thickness_m = 0.15e-3;
    ring.yield_stress_Pa = 1.4e9;
    const PhysicalConstants c = apply_ring(ring, {}, "test");
    // E w t^3 / 12 = 2e11 * 0.012 * 3.375e-12 / 12 = 6.75e-4 N m^2; 1.4e9 / 2e11 = 7e-3.
    EXPECT_NEAR(c.flexural_rigidity_Nm2, 6.75e-4, 1e-15);
    EXPECT_NEAR(c.yield_strain, 7e-3, 1e-15);
    EXPECT_EQ(c.strip_thickness_m, 0.15e-3);
    EXPECT_EQ(c.diameter_m, 0.1);  // not given: the paper's
}

TEST(Ring, TheLaterSourceWinsAndARigidityGivenOneWayReplacesTheOther) {
    RingDescription file;
    file.youngs_modulus_Pa = 2e11;
    file.width_m = 0.01;
    file.thickness_m = 0.2e-3;
    file.diameter_m = 0.15;
    RingDescription flags;
    flags.flexural_rigidity_Nm2 = 1e-3;
    const RingDescription merged = ring_over(file, flags);
    EXPECT_FALSE(merged.youngs_modulus_Pa);
    EXPECT_FALSE(merged.width_m);
    EXPECT_EQ(*merged.thickness_m, 0.2e-3);  // the strip's, either way
    EXPECT_EQ(*merged.diameter_m, 0.15);
    EXPECT_EQ(apply_ring(merged, {}, "test").flexural_rigidity_Nm2, 1e-3);
    // The thickness alone over a file's material: the rigidity of the thicker strip.
    RingDescription thicker;
    thicker.thickness_m = 0.3e-3;
    const PhysicalConstants c = apply_ring(ring_over(file, thicker), {}, "test");
    EXPECT_NEAR(c.flexural_rigidity_Nm2, 2e11 * 0.01 * std::pow(0.3e-3, 3) / 12, 1e-18);
    // k_bend on the command line is a rigidity on the paper's particle, over a problem's ring.
    const ChosenConstants chosen = choose_constants("", {{"k_bend", 0.2}}, file);
    EXPECT_NEAR(chosen.physical.flexural_rigidity_Nm2, 0.2 * kPaperEdge_m, 1e-18);
    EXPECT_EQ(chosen.physical.diameter_m, 0.15);
    EXPECT_THROW(choose_constants("", {{"k_bend", 0.2}}, {}, flags), InputError);
}

TEST(Ring, ABadDescriptionIsAClearError) {
    auto message = [](const RingDescription& ring) {
        try {
            (void)apply_ring(ring, {}, "my-ring.json: ring");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    RingDescription in_mm;
    in_mm.diameter_m = 150;
    EXPECT_NE(message(in_mm).find("diameter_m (--diameter) = 150 m is out of range"), std::string::npos)
        << message(in_mm);
    RingDescription no_thickness;
    no_thickness.youngs_modulus_Pa = 2e11;
    no_thickness.width_m = 0.012;
    EXPECT_NE(message(no_thickness).find("thickness_m (--thickness) is missing"), std::string::npos);
    RingDescription twice = no_thickness;
    twice.thickness_m = 1e-4;
    twice.flexural_rigidity_Nm2 = 1e-3;
    EXPECT_NE(message(twice).find("the rigidity is given twice"), std::string::npos);
    RingDescription stress_alone;
    stress_alone.yield_stress_Pa = 1e9;
    EXPECT_NE(message(stress_alone).find("needs youngs_modulus_Pa"), std::string::npos);
    RingDescription nan_mass;
    nan_mass.mass_kg = std::nan("");
    EXPECT_NE(message(nan_mass).find("mass_kg"), std::string::npos);
    RingDescription thick;
    thick.thickness_m = 0.02;  // in range alone, but a fifth of the diameter
    EXPECT_NE(message(thick).find("under a tenth of the diameter"), std::string::npos) << message(thick);

    EXPECT_THROW(parse_ring(nlohmann::json::parse(R"({"diameter": 0.15})"), "f.json"), InputError);
    EXPECT_THROW(parse_ring(nlohmann::json::parse(R"({"preset": "steel"})"), "f.json"), InputError);
    EXPECT_THROW(parse_ring(nlohmann::json::parse(R"({"mass_kg": "5 g"})"), "f.json"), InputError);
    EXPECT_THROW(parse_ring(nlohmann::json::parse(R"([0.15])"), "f.json"), InputError);
    EXPECT_THROW(read_ring_argument("steel"), InputError);
    // The preset first, whatever the order of the keys; the section reads back what it wrote.
    const RingDescription read = parse_ring(
        nlohmann::json::parse(R"({"diameter_m": 0.15, "preset": "paper", "mass_kg": 0.0069})"), "f.json");
    EXPECT_EQ(*read.diameter_m, 0.15);
    EXPECT_EQ(*read.mass_kg, 0.0069);
    EXPECT_EQ(*read.flexural_rigidity_Nm2, 6.95e-4);
    const RingDescription again = parse_ring(nlohmann::json::parse(ring_json(read).dump()), "again");
    EXPECT_EQ(ring_json(again), ring_json(read));
}

TEST(Ring, ConstantsPerUnitLengthOfStrip) {
    // A ring twice as large at the same N: particles twice as long, so the ground's twice as
    // stiff and damped (per unit length the same), the bending spring and damper half (R / l).
    PhysicalConstants large;
    large.diameter_m = 0.2;
    const Model a = make_model(PhysicalConstants{}, 64), b = make_model(large, 64);
    EXPECT_NEAR(b.k_ground / a.k_ground, 2.0, 1e-15);
    EXPECT_NEAR(b.b_ground / a.b_ground, 2.0, 1e-15);
    EXPECT_NEAR(b.k_bend / a.k_bend, 0.5, 1e-15);
    EXPECT_NEAR(b.b_bend / a.b_bend, 0.5, 1e-15);
    EXPECT_NEAR(b.edge_length_m / a.edge_length_m, 2.0, 1e-15);
    // And the user's k_bend stays on the paper's particle, whatever the ring.
    EXPECT_NEAR(constant_value(large, "k_bend"), constant_value(PhysicalConstants{}, "k_bend"), 1e-15);
}

// Full dynamic similarity: lengths x s, masses x mu, times x sqrt(s) keep gravity (s / tau^2 = 1),
// so every force must scale as mu: R_flex x mu s^2, the bending viscosity x mu s^2.5, the ground's
// stiffness per unit length x mu / s^2 and damping x mu / s^1.5 (both given per paper particle,
// whose length is fixed), energies x mu s. The discrete run is then the same run in other units,
// and the apex is s times as high to rounding: every scaling law of the model is checked at once
// (a ground scaled with 64 / N alone, or a b_bend referred to the ring's own particle, fails it).
TEST(Ring, DynamicSimilarityScalesTheJumpExactly) {
    const double s = 1.5, mu = 2.0, tau = std::sqrt(s);
    const PhysicalConstants paper;
    PhysicalConstants scaled = paper;
    scaled.diameter_m = paper.diameter_m * s;
    scaled.mass_kg = paper.mass_kg * mu;
    scaled.flexural_rigidity_Nm2 = paper.flexural_rigidity_Nm2 * mu * s * s;
    scaled.strip_thickness_m = paper.strip_thickness_m * s;
    set_constant(scaled, "b_bend", constant_value(paper, "b_bend") * mu * s * s * tau);
    set_constant(scaled, "k_ground", constant_value(paper, "k_ground") * mu / (s * s));
    set_constant(scaled, "b_ground", constant_value(paper, "b_ground") * mu / (s * tau));
    const double energy = 0.1163, dt = 1.5e-5;
    const Outcome a = jump(paper, energy, dt), b = jump(scaled, energy * mu * s, dt * tau, 2.0 * tau);
    EXPECT_NEAR(b.apex_height_m / (s * a.apex_height_m), 1.0, 1e-12);
    EXPECT_NEAR(b.start_height_m / (s * a.start_height_m), 1.0, 1e-12);
    EXPECT_NEAR(b.takeoff_time_s / (tau * a.takeoff_time_s), 1.0, 1e-9);
    EXPECT_NEAR(b.conversion, a.conversion, 1e-12);
}

// Material similarity: every length x s in one steel (E and density held), so mass x s^3,
// R_flex = E w t^3 / 12 x s^4, energy at the same shape x s^3, times x s. The elastic and inertial
// forces then both go as s^2, and so does the ground's spring with its stiffness per unit length
// held. A viscosity is not similar (its force goes as s): the dampers keep their damping ratios
// instead, the bending viscosity x s^5 and the ground's damping per unit length x s. Gravity alone
// is left to break it (its force x s^3), so the mismatch in conversion (take-off speed) must
// vanish in proportion as g does.
TEST(Ring, MaterialSimilarityHoldsWhereGravityVanishes) {
    const double s = 2.0;
    auto mismatch = [&](double gravity) {
        PhysicalConstants small;
        small.gravity_m_per_s2 = gravity;
        PhysicalConstants large = small;
        large.diameter_m = small.diameter_m * s;
        large.mass_kg = small.mass_kg * s * s * s;
        large.flexural_rigidity_Nm2 = small.flexural_rigidity_Nm2 * std::pow(s, 4);
        large.bend_damping_Nm2s = small.bend_damping_Nm2s * std::pow(s, 5);
        large.strip_thickness_m = small.strip_thickness_m * s;
        large.ground_damping_Ns_per_m = small.ground_damping_Ns_per_m * s;
        const double energy = 0.0793, dt = 1.5e-5;
        const Outcome a = jump(small, energy, dt), b = jump(large, energy * s * s * s, dt * s);
        return std::abs(b.conversion / a.conversion - 1);
    };
    const double at_g = mismatch(9.81), at_g_over_100 = mismatch(0.0981);
    EXPECT_GT(at_g, 1e-3);  // gravity matters for a ring of this size: the test has something to show
    // Proportional to g: a hundredth of the mismatch, within a factor 2 (second-order terms).
    EXPECT_LT(at_g_over_100, at_g / 50);
}

}  // namespace
}  // namespace ringjump
