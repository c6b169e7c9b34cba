// Thread-held shapes (sim/shapes/threads.hpp): the equilibrium checked as physics, force by force.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/forces/ground.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/shapes/threads.hpp>
#include <ringjump/optim/search/thread_fit.hpp>

namespace ringjump {
namespace {

constexpr double kLevel2_J = 7.93e-2;

// Every force on every particle but the edges' (bending springs as the simulator computes them,
// the threads' pulls at their tie points, gravity, the ground springs), then the edge tensions
// that balance them best (least squares, N unknowns against 2N equations). Returns the largest
// force left unbalanced on a particle.
double unbalanced_force(const Model& model, const ThreadHold& hold) {
    const Points& x = hold.position;
    const int n = model.particles;
    Points force = Points::Zero(2, n);
    add_bending_forces(model, x, force);
    add_ground_spring_forces(model, x, force);
    force.row(1).array() -= model.particle_mass_kg * model.constants.gravity_m_per_s2;
    for (const HeldThread& t : hold.threads) {
        const Eigen::Vector2d pull =
            t.tension_N * (hold.knot_m - tie_point(x, t.attachment)).normalized();
        force.col(t.attachment.edge) += (1 - t.attachment.fraction) * pull;
        force.col(wrap(t.attachment.edge + 1, n)) += t.attachment.fraction * pull;
    }
    // Edge k pulls particle k toward k + 1 and k + 1 toward k with its tension T_k.
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * n, n);
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d along = edge(x, k).normalized();
        a.block<2, 1>(2 * k, k) += along;
        a.block<2, 1>(2 * wrap(k + 1, n), k) -= along;
    }
    const Eigen::VectorXd f = Eigen::Map<const Eigen::VectorXd>(force.data(), 2 * n);
    const Eigen::VectorXd tension = a.colPivHouseholderQr().solve(-f);
    const Eigen::VectorXd left = f + a * tension;
    double worst = 0;
    for (int j = 0; j < n; ++j) worst = std::max(worst, left.segment<2>(2 * j).norm());
    return worst;
}

Eigen::Vector2d knot_resultant(const ThreadHold& hold) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const HeldThread& t : hold.threads)
        sum += t.tension_N * (tie_point(hold.position, t.attachment) - hold.knot_m).normalized();
    return sum;
}

// The stated tolerance: every particle balanced to 1e-6 of the ring's weight (45 mN), against
// forces of order newtons (the threads) and tenths of a newton (bending, per particle).
constexpr double kBalance = 1e-6;

TEST(Threads, EquilibriumBalancesEveryParticleAndTheKnot) {
    const Model model = make_model(PhysicalConstants{}, 64);
    // Three threads: the bottom pulled up, two points of the top pulled down, unequal lengths.
    const std::vector<ThreadTie> ties = {{0.0, 1.0}, {0.42, 0.8}, {0.6, 0.9}};
    const ThreadHold hold = hold_at_energy(model, ties, kLevel2_J);
    EXPECT_NEAR(hold.bending_energy_J / kLevel2_J, 1.0, 1e-9);
    EXPECT_LT(hold.max_edge_error_m, 1e-12);
    double biggest_tension = 0;
    for (const HeldThread& t : hold.threads) {
        EXPECT_GT(t.tension_N, 0) << "thread at " << t.at;
        EXPECT_FALSE(t.slack);
        EXPECT_NEAR(t.distance_m, t.length_m, 1e-12);
        biggest_tension = std::max(biggest_tension, t.tension_N);
    }
    EXPECT_GT(biggest_tension, 10 * model.weight_N());  // the threads carry far more than the weight
    EXPECT_LT(unbalanced_force(model, hold), kBalance * model.weight_N());
    EXPECT_LT(knot_resultant(hold).norm(), kBalance * model.weight_N());
    // It rests on the ground: the ground springs carry the weight (the threads are internal).
    double ground = 0;
    for (int j = 0; j < model.particles; ++j)
        ground += model.k_ground * penetration(hold.position(1, j));
    EXPECT_NEAR(ground / model.weight_N(), 1.0, kBalance);
    // The lengths are the layout's: ratios kept, one common factor.
    for (std::size_t k = 0; k < ties.size(); ++k)
        EXPECT_NEAR(hold.threads[k].length_m,
                    hold.length_factor * ties[k].length_ratio * 0.5 * model.constants.diameter_m,
                    1e-15);
}

TEST(Threads, TheBalanceCheckSeesAWrongTension) {
    // The check is not empty: the same equilibrium with one tension 1 % off fails it.
    const Model model = make_model(PhysicalConstants{}, 64);
    ThreadHold hold = hold_at_energy(model, {{0.0, 1.0}, {0.42, 0.8}, {0.6, 0.9}}, kLevel2_J);
    hold.threads[1].tension_N *= 1.01;
    EXPECT_GT(unbalanced_force(model, hold), 100 * kBalance * model.weight_N());
    EXPECT_GT(knot_resultant(hold).norm(), 100 * kBalance * model.weight_N());
}

TEST(Threads, TwoThreadsPullTheirTiesStraightTogether) {
    // Two threads through a knot are one string: the knot lies on the line between the ties,
    // both carry the same tension, and a left-right symmetric layout gives a symmetric ring.
    const Model model = make_model(PhysicalConstants{}, 64);
    const ThreadHold hold = hold_at_energy(model, {{0.25, 1.0}, {0.75, 1.0}}, kLevel2_J);
    EXPECT_NEAR(hold.threads[0].tension_N / hold.threads[1].tension_N, 1.0, 1e-9);
    const Eigen::Vector2d a = tie_point(hold.position, hold.threads[0].attachment);
    const Eigen::Vector2d b = tie_point(hold.position, hold.threads[1].attachment);
    EXPECT_NEAR((a - b).norm(), hold.threads[0].length_m + hold.threads[1].length_m, 1e-12);
    EXPECT_LT(unbalanced_force(model, hold), kBalance * model.weight_N());
    const double cx = hold.position.row(0).mean();
    EXPECT_NEAR(hold.knot_m.x(), cx, 1e-9);
}

TEST(Threads, ASlackThreadCarriesNothingAndALayoutThatNeedsItToPushIsRefused) {
    const Model model = make_model(PhysicalConstants{}, 64);
    // The third thread is forty times as long as the others: it never tightens.
    const std::vector<ThreadTie> ties = {{0.25, 1.0}, {0.75, 1.0}, {0.5, 40.0}};
    const ThreadHold hold = hold_at_energy(model, ties, kLevel2_J);
    EXPECT_TRUE(hold.threads[2].slack);
    EXPECT_EQ(hold.threads[2].tension_N, 0.0);
    EXPECT_LT(hold.threads[2].distance_m, hold.threads[2].length_m - 1e-3);
    EXPECT_LT(unbalanced_force(model, hold), kBalance * model.weight_N());
    double violation = 0;
    EXPECT_NE(hold_problems(hold, violation).find("push"), std::string::npos);
    EXPECT_GT(violation, 1e-3);

    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::threads;
    spec.profile.threads = ties;
    spec.stored_energy_J = kLevel2_J;
    try {
        (void)make_shape(model, spec, "the layout");
        FAIL() << "a layout that needs a thread to push was built";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("would have to push"), std::string::npos) << e.what();
    }
}

TEST(Threads, ALayoutThatCannotStoreTheEnergyIsRefused) {
    // Both threads tied on one edge: shortening them cannot bend the ring at all.
    const Model model = make_model(PhysicalConstants{}, 64);
    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::threads;
    spec.profile.threads = {{0.30, 1.0}, {0.305, 1.0}};
    spec.stored_energy_J = kLevel2_J;
    const ShapeResult r = build_shape(model, spec);
    EXPECT_FALSE(r.validity.valid());
    EXPECT_NE(r.validity.problems().find("cannot hold the ring"), std::string::npos)
        << r.validity.problems();
}

TEST(Threads, AShapeFileBuildsAndSimulatesFromItsEquilibrium) {
    const nlohmann::json document = nlohmann::json::parse(R"({
        "particles": 64,
        "shape": {"basis": "threads",
                  "threads": [{"at": 0.0, "length_ratio": 1.0}, {"at": 0.42, "length_ratio": 0.8},
                              {"at": 0.58, "length_ratio": 0.8}]}})");
    const ShapeProblem problem = parse_shape_problem(document, "test");
    ASSERT_EQ(problem.spec.profile.threads.size(), 3u);
    const Model model = make_model(PhysicalConstants{}, problem.particles);
    ShapeSpec spec = problem.spec;
    spec.stored_energy_J = kLevel2_J;
    const ShapeResult r = build_shape(model, spec);
    ASSERT_TRUE(r.validity.valid()) << r.validity.problems();
    ASSERT_TRUE(r.hold.has_value());
    EXPECT_NEAR(bending_energy(model, r.position) / kLevel2_J, 1.0, 1e-9);
    EXPECT_NEAR(r.position.row(1).minCoeff(), 0.0, 1e-15);  // placed on the ground
    // Symmetric layout, symmetric ring: the knot on the axis through the centre of gravity.
    EXPECT_NEAR(r.hold->knot_m.x(), r.position.row(0).mean(), 1e-9);
    // Released, it jumps (the threads are cut: the simulator starts from the equilibrium at rest).
    const Outcome outcome = simulate({model, r.position}, RunOptions{});
    EXPECT_EQ(outcome.status, RunStatus::ok);
    EXPECT_NEAR(outcome.stored_energy_J / kLevel2_J, 1.0, 1e-9);
    EXPECT_GT(outcome.apex_height_m, outcome.start_height_m);
}

TEST(Threads, ShapeFilesAreReadStrictly) {
    auto parse = [](const std::string& text) {
        return parse_shape_problem(nlohmann::json::parse(text), "f.json");
    };
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": 0.6, "length_ratio": 1, "colour": 1}]}})"),
                 InputError);
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": "x", "length_ratio": 1}]}})"),
                 InputError);
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1}]}})"),
                 InputError);  // one thread
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": 1.2, "length_ratio": 1}]}})"),
                 InputError);  // at outside [0, 1)
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": 0.5, "length_ratio": -1}]}})"),
                 InputError);
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "cosines": [],
                        "threads": [{"at": 0.1, "length_ratio": 1}, {"at": 0.5, "length_ratio": 1}]}})"),
                 InputError);  // a key of another basis
    // What fit-threads --out writes: its "fit" says how the layout was found.
    EXPECT_NO_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": 0.5, "length_ratio": 1}]}, "fit": {"target": "cap", "rms_distance_m": 0.003}})"));
    EXPECT_THROW(parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                        {"at": 0.5, "length_ratio": 1}]}, "fit": 3})"),
                 InputError);
    try {
        (void)parse(R"({"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1},
                       {"at": 0.6, "length": 1}]}})");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("f.json: shape.threads[1]"), std::string::npos) << e.what();
    }
}

// --- The fit: the layout nearest a shape (fit_threads, fit_threads_from_starts).

// A shape made by a known layout, placed on the ground as the fit places its target.
ThreadHold known_hold(const Model& model, const std::vector<ThreadTie>& ties) {
    ThreadHold hold = hold_at_energy(model, ties, kLevel2_J);
    place_hold_on_ground(hold);
    return hold;
}

// Arc positions compared around the ring (0.999 is next to 0.001).
double arc_gap(double a, double b) {
    const double d = std::abs(a - b);
    return std::min(d, 1 - d);
}

// The layout's ties at the known ones, in any order (threads are alike): arc positions within
// 1e-4 of the circumference (0.6 % of an edge of 64), lengths within 1 um of some 20 mm, and the
// shape within 1 um RMS. The equilibria are solved to 1e-12 m, so an exact fit is as close as
// Levenberg-Marquardt's tolerances (1e-10 of the cost, 1e-8 of the parameters) stop it.
void expect_recovered(const ThreadFit& fit, const ThreadHold& known) {
    EXPECT_LT(fit.rms_m, 1e-6);
    ASSERT_EQ(fit.ties.size(), known.threads.size());
    std::vector<bool> used(known.threads.size(), false);
    for (std::size_t k = 0; k < fit.ties.size(); ++k) {
        std::size_t nearest = 0;
        for (std::size_t j = 1; j < known.threads.size(); ++j)
            if (arc_gap(fit.ties[k].at, known.threads[j].at) < arc_gap(fit.ties[k].at, known.threads[nearest].at))
                nearest = j;
        EXPECT_FALSE(used[nearest]) << "two threads at the known tie " << nearest;
        used[nearest] = true;
        EXPECT_LT(arc_gap(fit.ties[k].at, known.threads[nearest].at), 1e-4) << "thread " << k;
        EXPECT_NEAR(fit.hold.threads[k].length_m, known.threads[nearest].length_m, 1e-6) << "thread " << k;
    }
    double violation = 0;
    EXPECT_EQ(hold_problems(fit.hold, violation), "");
}

const std::vector<ThreadTie> kKnownLayout = {{0.0, 1.0}, {0.42, 0.8}, {0.6, 0.9}};

TEST(ThreadFit, RecoversTheLayoutThatMadeTheShape) {
    const Model model = make_model(PhysicalConstants{}, 64);
    const ThreadHold known = known_hold(model, kKnownLayout);
    // Every tie off by a third to a whole edge, the ratios all one.
    const ThreadFit fit =
        fit_threads(model, known.position, kLevel2_J, {{0.01, 1.0}, {0.40, 1.0}, {0.62, 1.0}});
    expect_recovered(fit, known);
    EXPECT_GT(fit.iterations, 1);
    EXPECT_GE(fit.evaluations, fit.iterations);
}

TEST(ThreadFit, AStartThatCannotBeHeldDoesNotEndTheFit) {
    const Model model = make_model(PhysicalConstants{}, 64);
    const ThreadHold known = known_hold(model, kKnownLayout);
    // All three ties on one edge: shortening them cannot bend the ring.
    const std::vector<ThreadTie> unholdable = {{0.300, 1.0}, {0.302, 1.0}, {0.304, 1.0}};
    try {
        (void)fit_threads(model, known.position, kLevel2_J, unholdable, 5);
        FAIL() << "a start that cannot be held gave a fit";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("start layout cannot be held"), std::string::npos) << e.what();
    }
    const ThreadMultiFit fits = fit_threads_from_starts(
        model, known.position, kLevel2_J, {unholdable, {{0.01, 1.0}, {0.40, 1.0}, {0.62, 1.0}}}, 30);
    ASSERT_EQ(fits.starts.size(), 2u);
    EXPECT_FALSE(fits.starts[0].ok);
    EXPECT_NE(fits.starts[0].error.find("cannot hold the ring"), std::string::npos) << fits.starts[0].error;
    ASSERT_EQ(fits.best, 1);
    expect_recovered(fits.starts[1].fit, known);
}

TEST(ThreadFit, ARejectedStepDoesNotEndTheFit) {
    // From the top and two points low on the sides, Gauss-Newton's steps overshoot into
    // layouts that cannot be held; each is a rejected step, and the fit goes on to the known
    // layout (the threads' roles swapped: the one from the top goes to 0.42).
    const Model model = make_model(PhysicalConstants{}, 64);
    const ThreadHold known = known_hold(model, kKnownLayout);
    const ThreadFit fit = fit_threads(model, known.position, kLevel2_J, {{0.5, 1.0}, {0.2, 1.0}, {0.8, 1.0}}, 60);
    EXPECT_GT(fit.failed_evaluations, 0);
    expect_recovered(fit, known);
}

TEST(ThreadFit, TheStartsAreGivenSymmetricThenSeededRandom) {
    const std::vector<ThreadTie> given = {{0.5, 1.0}, {0.1, 1.0}, {0.9, 1.0}};
    const auto starts = thread_fit_starts(3, 12, 7, {given});
    ASSERT_EQ(starts.size(), 12u);
    EXPECT_EQ(starts[0][1].at, 0.1);
    for (int i = 1; i <= 6; ++i) {  // symmetric about the axis u = 0, 1/2: u and 1 - u both in
        for (const ThreadTie& t : starts[i]) {
            bool mirrored = false;
            for (const ThreadTie& m : starts[i]) mirrored |= arc_gap(t.at, 1 - m.at) < 1e-12;
            EXPECT_TRUE(mirrored) << "start " << i << " at " << t.at;
        }
    }
    EXPECT_NEAR(arc_gap(starts[1][1].at, starts[1][0].at), 1.0 / 3, 1e-12);  // spread evenly
    for (const auto& s : starts) EXPECT_EQ(validate_threads(s), "");
    const auto again = thread_fit_starts(3, 12, 7, {given});
    const auto other = thread_fit_starts(3, 12, 8, {given});
    bool differs = false;
    for (int i = 0; i < 12; ++i)
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(starts[i][k].at, again[i][k].at);
            EXPECT_EQ(starts[i][k].length_ratio, again[i][k].length_ratio);
            differs |= starts[i][k].at != other[i][k].at;
        }
    EXPECT_TRUE(differs);  // the seed is used
    EXPECT_THROW(thread_fit_starts(3, 0, 1), InputError);
    EXPECT_THROW(thread_fit_starts(3, 4, 1, {{{0.1, 1.0}, {0.5, 1.0}}}), InputError);  // 2 threads
}

TEST(ThreadFit, TheBestStartIsTheSameOnAnyThreadCount) {
    const Model model = make_model(PhysicalConstants{}, 64);
    const ThreadHold known = known_hold(model, kKnownLayout);
    const auto starts = thread_fit_starts(3, 3, 1, {{{0.01, 1.0}, {0.40, 1.0}, {0.62, 1.0}}});
    const ThreadMultiFit one = fit_threads_from_starts(model, known.position, kLevel2_J, starts, 4, 1);
    const ThreadMultiFit two = fit_threads_from_starts(model, known.position, kLevel2_J, starts, 4, 2);
    ASSERT_GE(one.best, 0);
    EXPECT_EQ(one.best, two.best);
    for (std::size_t i = 0; i < starts.size(); ++i) {
        EXPECT_EQ(one.starts[i].ok, two.starts[i].ok);
        EXPECT_EQ(one.starts[i].fit.rms_m, two.starts[i].fit.rms_m);  // bit for bit
    }
}

TEST(ThreadFit, TheFitStaysWithinTheElasticLimit) {
    // The cup at level 3: the held shapes nearest it bend sharper than the strip can (from the
    // hand-given start, 10 iterations without the strain's penalty end at a surface strain of
    // 0.0087 against the yield's 0.0068). With it, the fit ends within the limit, a valid shape.
    SceneRequest request;
    request.shape = "cup";
    request.level = 3;
    const Scene cup = make_scene(request, PhysicalConstants{});
    const double energy = bending_energy(cup.model, cup.initial_position);
    const ThreadFit fit = fit_threads(cup.model, cup.initial_position, energy,
                                      {{0.5, 1.0}, {0.15, 1.0}, {0.85, 1.0}}, 10);
    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::threads;
    spec.profile.threads = fit.ties;
    spec.stored_energy_J = energy;
    const ShapeResult shape = build_shape(cup.model, spec);
    EXPECT_GT(shape.validity.strain_margin, 0) << shape.validity.max_strain;
    EXPECT_TRUE(shape.validity.valid()) << shape.validity.problems();
}

}  // namespace
}  // namespace ringjump
