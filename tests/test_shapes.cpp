#include <gtest/gtest.h>

#include <ringjump/sim/run/simulate.hpp>

#include <cmath>
#include <random>

#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

void expect_exact(const Model& model, const ShapeResult& r, double energy_J) {
    ASSERT_TRUE(r.validity.closed) << r.validity.problems();
    EXPECT_LT(r.validity.closure_gap_m, 1e-12);
    EXPECT_LT(std::abs(0.5 * model.k_bend * r.theta.squaredNorm() / energy_J - 1), 1e-9);
    EXPECT_LT(std::abs(r.theta.sum()), 1e-12);  // total turning 2 pi
    EXPECT_LT(max_edge_strain(model, r.position), 1e-12);  // including the closing edge
    EXPECT_NEAR(bending_energy(model, r.position), energy_J, 1e-9 * energy_J);
    EXPECT_NEAR(r.position.row(1).minCoeff(), 0.0, 1e-15);  // on the ground
}

TEST(Shapes, EveryBasisClosesExactlyAtItsEnergy) {
    const Model model = paper_model(64);
    std::mt19937 random(42);
    std::uniform_real_distribution<double> coefficient(-1.0, 1.0);
    for (int trial = 0; trial < 10; ++trial) {
        ShapeSpec fourier;
        fourier.profile.basis = CurvatureProfile::Basis::fourier;
        for (int n = 2; n <= 5; ++n) {
            fourier.profile.cosines.push_back(coefficient(random) / n);
            fourier.profile.sines.push_back(coefficient(random) / n);
        }
        ShapeSpec nodes;
        nodes.profile.basis = CurvatureProfile::Basis::nodes;
        for (int k = 0; k < 8; ++k) nodes.profile.nodes.push_back(coefficient(random));
        ShapeSpec bumps;
        bumps.profile.basis = CurvatureProfile::Basis::bumps;
        bumps.profile.bumps = {{0.5 * (1 + coefficient(random)), 0.08, -1.0},
                               {0.5 * (1 + coefficient(random)), 0.1, coefficient(random)}};
        for (ShapeSpec* spec : {&fourier, &nodes, &bumps}) {
            spec->stored_energy_J = 0.02 + 0.02 * (1 + coefficient(random));
            spec->self_gap_m = 0;  // closure is the point here, not validity
            spec->yield_strain = 1;
            expect_exact(model, build_shape(model, *spec), spec->stored_energy_J);
        }
    }
}

TEST(Shapes, FlatRunsAreStraightAndTheRestClosesAroundThem) {
    const Model model = paper_model(64);
    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::bumps;
    spec.profile.bumps = {{0.5, 0.06, -1.0}};
    spec.profile.flat_runs = {{0.0, 9}};
    spec.stored_energy_J = 0.1163;
    const ShapeResult r = build_shape(model, spec);
    expect_exact(model, r, 0.1163);
    for (int j = -4; j <= 4; ++j)
        EXPECT_NEAR(turning_angle(r.position, wrap(j, 64)), 0.0, 1e-14) << "particle " << j;
}

TEST(Shapes, TheValidityErrorsSayWhyAndMeasureHowFar) {
    const Model model = paper_model(64);
    // Cannot close: 50 straight particles leave 14 edges to come back with.
    ShapeSpec long_flat;
    long_flat.profile.basis = CurvatureProfile::Basis::bumps;
    long_flat.profile.bumps = {{0.5, 0.1, -1.0}};
    long_flat.profile.flat_runs = {{0.0, 50}};
    long_flat.stored_energy_J = 0.1163;
    const ShapeResult open = build_shape(model, long_flat);
    EXPECT_FALSE(open.validity.closed);
    EXPECT_NE(open.validity.problems().find("cannot close"), std::string::npos);

    // Elastic limit: narrower dents bend harder; the margin says by how much.
    ShapeSpec dent;
    dent.profile.basis = CurvatureProfile::Basis::bumps;
    dent.stored_energy_J = 0.1163;
    dent.profile.bumps = {{0.0, 0.03, -1.0}};
    const ShapeResult sharp = build_shape(model, dent);
    dent.profile.bumps = {{0.0, 0.06, -1.0}};
    const ShapeResult gentle = build_shape(model, dent);
    EXPECT_LT(sharp.validity.strain_margin, 0);
    EXPECT_GT(gentle.validity.strain_margin, 0);
    EXPECT_TRUE(gentle.validity.valid());
    EXPECT_NE(sharp.validity.problems().find("elastic limit"), std::string::npos);
    EXPECT_THROW(make_shape(model, [&] { ShapeSpec s = dent; s.profile.bumps = {{0.0, 0.03, -1.0}}; return s; }(), "dent"),
                 InputError);

    // Touching itself: the oval at high energy folds until its sides meet.
    ShapeSpec oval;
    oval.profile.basis = CurvatureProfile::Basis::fourier;
    oval.profile.cosines = {-1.0};
    oval.profile.sines = {0.0};
    oval.yield_strain = 1;
    oval.stored_energy_J = 0.3;
    const ShapeResult folded = build_shape(model, oval);
    EXPECT_LT(folded.validity.self_clearance_m, 0);
    EXPECT_NE(folded.validity.problems().find("closer to itself"), std::string::npos);
    oval.stored_energy_J = 0.1;
    EXPECT_GT(build_shape(model, oval).validity.self_clearance_m, 0);

    // Cannot stand: a lopsided shape, kept as built, or turned to rest.
    ShapeSpec lopsided;
    lopsided.profile.basis = CurvatureProfile::Basis::fourier;
    lopsided.profile.cosines = {0.3, 0.4};
    lopsided.profile.sines = {1.0, 0.0};
    lopsided.stored_energy_J = 0.05;
    lopsided.rotate_to_rest = false;
    const ShapeResult kept = build_shape(model, lopsided);
    EXPECT_GT(kept.validity.stand_offset_m, 1e-3);
    EXPECT_NE(kept.validity.problems().find("cannot stand"), std::string::npos);
    lopsided.rotate_to_rest = true;
    const ShapeResult turned = build_shape(model, lopsided);
    EXPECT_TRUE(turned.validity.rotated);
    EXPECT_TRUE(turned.validity.valid()) << turned.validity.problems();
    // Resting on an edge: two particles on the ground with the centre of gravity between them.
    int touching = 0;
    double left = 1, right = -1;
    for (int j = 0; j < 64; ++j)
        if (turned.position(1, j) < 1e-12) {
            ++touching;
            left = std::min(left, turned.position(0, j));
            right = std::max(right, turned.position(0, j));
        }
    EXPECT_GE(touching, 2);
    EXPECT_LT(left, turned.position.row(0).mean());
    EXPECT_GT(right, turned.position.row(0).mean());
}

// Particles touching the ground (within a nanometre) and the runs they form.
std::vector<std::vector<int>> contact_runs(const Points& x) {
    std::vector<std::vector<int>> runs;
    const int n = static_cast<int>(x.cols());
    int start = 0;
    while (start < n && x(1, start) < 1e-9) ++start;  // begin outside a run
    for (int k = 1; k <= n; ++k) {
        const int j = (start + k) % n;
        if (x(1, j) < 1e-9) {
            if (runs.empty() || runs.back().back() != wrap(j - 1, n)) runs.emplace_back();
            runs.back().push_back(j);
        }
    }
    return runs;
}

double turning_at(const Points& x, double u) {
    return turning_angle(x, static_cast<int>(std::lround(u * x.cols())) % x.cols());
}

TEST(Shapes, ThePresetsMatchThePapersWords) {
    for (int level = 1; level <= 3; ++level) {
        SceneRequest request;
        request.level = level;
        const std::string at = " at level " + std::to_string(level);

        request.shape = "cap";  // touches at one point on each side; lower middle concave
        Points x = make_scene(request, PhysicalConstants{}).initial_position;
        auto runs = contact_runs(x);
        ASSERT_EQ(runs.size(), 2u) << "cap" << at;
        EXPECT_GT(std::abs(x(0, runs[0][0]) - x(0, runs[1][0])), 0.02) << "cap" << at;
        EXPECT_LT(turning_at(x, 0.0), 0) << "cap" << at;
        EXPECT_GT(x(1, 0), 1e-3) << "cap" << at;  // the dent is lifted off the ground
        EXPECT_GT(turning_at(x, 0.5), 0) << "cap" << at;

        request.shape = "cup";  // rests on its convex lower middle; top concave
        x = make_scene(request, PhysicalConstants{}).initial_position;
        runs = contact_runs(x);
        ASSERT_EQ(runs.size(), 1u) << "cup" << at;
        for (int j : runs[0]) EXPECT_LT(std::abs(x(0, j)), 0.005) << "cup" << at;
        EXPECT_GT(turning_at(x, 0.0), 0) << "cup" << at;
        EXPECT_LT(turning_at(x, 0.5), 0) << "cup" << at;

        request.shape = "peanut";  // concave top and bottom
        x = make_scene(request, PhysicalConstants{}).initial_position;
        EXPECT_LT(turning_at(x, 0.0), 0) << "peanut" << at;
        EXPECT_LT(turning_at(x, 0.5), 0) << "peanut" << at;

        request.shape = "dish";  // rests on a flat run of several particles; top concave
        x = make_scene(request, PhysicalConstants{}).initial_position;
        runs = contact_runs(x);
        ASSERT_EQ(runs.size(), 1u) << "dish" << at;
        EXPECT_GE(runs[0].size(), 5u) << "dish" << at;
        EXPECT_LT(turning_at(x, 0.5), 0) << "dish" << at;
    }
}

// Each preset file states the height its shape jumps at level 3 at dt = 2.5e-6 s (to 0.1 mm,
// written by fit-presets and refreshed when the integrator changed): the code must give it.
// Beside it, the independent check: the presets fitted to the paper's simulation (dish 1171 mm,
// peanut 980 mm) are within 0.2 % of it, and the two that cannot reach theirs (cap 457 mm, cup
// 669 mm: the narrowest dent the strip takes) jump above it.
TEST(Shapes, PresetsStoreTheHeightTheCodeGives) {
    const std::vector<PaperRow> table = paper_table();
    for (const std::string& name : paper_shapes()) {
        const ShapeProblem preset = preset_problem(name);
        SceneRequest request;
        request.shape = name;
        request.level = 3;
        RunOptions fine;
        fine.dt_s = 2.5e-6;
        const double apex_mm = 1e3 * simulate(make_scene(request, PhysicalConstants{}), fine).apex_height_m;
        EXPECT_NEAR(apex_mm, preset.preset.at("level3_apex_mm").get<double>(), 0.05) << name;
        double paper_mm = 0;
        for (const PaperRow& row : table)
            if (row.shape == name && row.level == 3) paper_mm = 1e3 * row.paper_simulation_m;
        if (name == "dish" || name == "peanut") EXPECT_NEAR(apex_mm, paper_mm, 2e-3 * paper_mm) << name;
        else EXPECT_GT(apex_mm, paper_mm) << name;
    }
}

TEST(Shapes, ProfilesSurviveAJsonRoundTrip) {
    const ShapeProblem dish = preset_problem("dish");
    nlohmann::json document = {{"shape", profile_to_json(dish.spec.profile)}};
    const ShapeProblem again = parse_shape_problem(document, "round trip");
    EXPECT_EQ(again.spec.profile.bumps.size(), dish.spec.profile.bumps.size());
    EXPECT_EQ(again.spec.profile.bumps[0].width, dish.spec.profile.bumps[0].width);
    EXPECT_EQ(again.spec.profile.flat_runs[0].particles, dish.spec.profile.flat_runs[0].particles);
}

TEST(Shapes, MalformedProblemsNameTheKey) {
    auto message = [](const char* text) {
        try {
            parse_shape_problem(nlohmann::json::parse(text), "p.json");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(message(R"({"shape": {"basis": "bumps", "bumps": [{"at": 0, "width": "x", "height": 1}]}})"),
              "p.json: shape.bumps[0].width: expected a number, found \"x\"");
    EXPECT_EQ(message(R"({"shape": {"basis": "splines"}})"),
              "p.json: shape.basis: unknown basis 'splines' (fourier, nodes, bumps or threads)");
    EXPECT_EQ(message(R"({"particles": 64})"), "p.json: (top): missing key 'shape'");
    EXPECT_NE(message(R"({"shape": {"basis": "nodes", "nodes": [1, 2]}})").find("at least 4 nodes"),
              std::string::npos);
}

}  // namespace
}  // namespace ringjump

namespace ringjump {
namespace {

// A flat run keeps its share of the circumference when a problem is built at another N, with
// the parity of its count (so a run centred on a particle stays symmetric about it).
TEST(Shapes, FlatRunsKeepTheirShareOfTheRingAtAnotherParticleCount) {
    CurvatureProfile::FlatRun run{0.0, 9, 64};
    EXPECT_EQ(run.particles_at(64), 9);
    EXPECT_EQ(run.particles_at(32), 5);
    EXPECT_EQ(run.particles_at(128), 19);
    EXPECT_EQ(run.particles_at(256), 37);
    EXPECT_EQ((CurvatureProfile::FlatRun{0.0, 8, 64}.particles_at(128)), 16);
    EXPECT_EQ((CurvatureProfile::FlatRun{0.0, 9, 0}.particles_at(128)), 9);  // no reference N

    // The dish preset at N = 64 and 128: the same length of straight foot, within one edge.
    const ShapeProblem dish = preset_problem("dish");
    for (int n : {64, 128}) {
        const Model model = make_model(PhysicalConstants{}, n);
        ShapeSpec spec = dish.spec;
        spec.stored_energy_J = level_energy(3);
        const ShapeResult shape = build_shape(model, spec);
        ASSERT_TRUE(shape.validity.valid());
        int straight = 0;
        for (int j = 0; j < n; ++j) straight += shape.theta(j) == -model.rest_turning_rad;
        EXPECT_EQ(straight, n == 64 ? 9 : 19);
        const double foot_m = (straight - 1) * model.edge_length_m;
        EXPECT_NEAR(foot_m, 8 * kPi * 0.1 / 64, kPi * 0.1 / 64) << "N = " << n;
    }
}

}  // namespace
}  // namespace ringjump
