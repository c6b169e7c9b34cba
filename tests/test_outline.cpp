// Traced outlines (sim/shapes/outline.hpp): resampled to particles at equal arc length whatever their
// units, direction and spacing; the distance reported against cases solved by hand; smoothing
// against its closed form; fast on a million points; bad outlines refused with what and where.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>

#include "helpers.hpp"
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace ringjump {
namespace {

constexpr double kRadius_m = 0.05;  // the paper's ring: circumference pi 0.1 m

// The circle of radius r at n points, counterclockwise from the bottom, at the angles
// 2 pi k / n + skew sin(2 pi k / n) (uneven for skew != 0; monotone for |skew| < 1).
Points circle(int n, double r = kRadius_m, double skew = 0) {
    Points x(2, n);
    for (int k = 0; k < n; ++k) {
        const double u = 2 * kPi * k / n, t = u + skew * std::sin(u);
        x.col(k) << r * std::sin(t), r - r * std::cos(t);
    }
    return x;
}

// The ellipse with semi-axes ratio b : b (x : y) at the same uneven angles, counterclockwise
// from the bottom point (0, -b) .
Points ellipse(int n, double a, double b, double skew) {
    Points x(2, n);
    for (int k = 0; k < n; ++k) {
        const double u = 2 * kPi * k / n, t = u + skew * std::sin(u);
        x.col(k) << a * std::sin(t), -b * std::cos(t);
    }
    return x;
}

// The same points the other way round, the first kept first.
Points clockwise(const Points& x) {
    Points y = x;
    for (Eigen::Index j = 1; j < x.cols(); ++j) y.col(j) = x.col(x.cols() - j);
    return y;
}

double longest_step(const Points& x) {
    double h = 0;
    for (int j = 0; j < x.cols(); ++j) h = std::max(h, edge(x, j).norm());
    return h;
}

void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& fragments) {
    try {
        f();
        ADD_FAILURE() << "no InputError; expected one saying: " << fragments.front();
    } catch (const InputError& e) {
        for (const std::string& fragment : fragments)
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
                << "'" << fragment << "' not in: " << e.what();
    }
}

std::string write_csv(const std::string& name, const Points& x, double per_metre = 1) {
    const auto path = std::filesystem::temp_directory_path() / ("ringjump-outline-" + name);
    std::ofstream out(path);
    out << "x,y\n" << std::setprecision(17);
    for (int j = 0; j < x.cols(); ++j) out << x(0, j) * per_metre << ',' << x(1, j) * per_metre << '\n';
    return path.string();
}

// The chord's sagitta: the regular N-gon inscribed in a circle is at most R (1 - cos(pi / N))
// from it, at its edge midpoints; equal arc length on a finely sampled circle gives that N-gon.
TEST(Outline, TheLargestDistanceOfAnInscribedPolygonIsTheChordsSagitta) {
    const int fine = 96000;  // a multiple of every N here: the N-gon's vertices are fine points
    const Points outline = circle(fine);
    for (int n : {8, 12, 64}) {
        const Points polygon = resample_at_equal_arc(outline, n);
        for (int j = 0; j < n; ++j)
            EXPECT_NEAR((polygon.col(j) - Eigen::Vector2d(0, kRadius_m)).norm(), kRadius_m, 1e-15);
        // The fine polygon itself lies within R (1 - cos(pi / fine)) = 2.7e-11 m of the circle.
        const double sagitta = kRadius_m * (1 - std::cos(kPi / n));
        EXPECT_NEAR(largest_distance(polygon, outline), sagitta, 1e-10) << n;
        EXPECT_NEAR(largest_distance(outline, polygon), sagitta, 1e-10) << n;
    }
}

// On exact edges, the circle's regular N-gon has edge l = pi d / N: its vertices at
// R_c = l / (2 sin(pi / N)) outside the circle, its edge midpoints at a = l / (2 tan(pi / N))
// inside. It stores no bending energy (every turn is 2 pi / N).
TEST(Outline, ACircleBecomesTheRegularPolygonOnExactEdges) {
    for (int n : {8, 16, 64}) {
        const Model model = testing::paper_model(n);
        const TracedRing ring = ring_from_outline(model, clean_outline(circle(96000), 1, "circle"),
                                                  std::nullopt, "circle");
        const double l = model.edge_length_m;
        const double vertex = l / (2 * std::sin(kPi / n)), midpoint = l / (2 * std::tan(kPi / n));
        EXPECT_NEAR(ring.report.max_distance_m, std::max(vertex - kRadius_m, kRadius_m - midpoint), 1e-10) << n;
        const Eigen::Vector2d centre = ring.position.rowwise().mean();
        for (int j = 0; j < n; ++j) EXPECT_NEAR((ring.position.col(j) - centre).norm(), vertex, 1e-12);
        EXPECT_LT(ring.report.stored_energy_J, 1e-20);
        EXPECT_NEAR(ring.report.scale, 1.0, 1e-9);  // the fine circle's perimeter is pi d less 2e-10
        EXPECT_FALSE(ring.report.turned_round);
        EXPECT_NEAR(ring.position.row(1).minCoeff(), 0.0, 1e-15);  // on the ground
    }
}

// An ellipse as traced: uneven angles, in metres or millimetres, either direction, the last point
// repeating the first or not. The same outline in other units or the other way round gives the
// same particles to rounding; another sampling of it gives them to the sampling's error.
TEST(Outline, AnEllipseInAnyUnitsAndDirectionGivesTheSameParticlesAndApex) {
    const Model model = testing::paper_model(64);
    // Semi-axes 1.35 : 1 with the ring's circumference (Ramanujan's second formula, 1e-10 here).
    const double q = 1.35, h = std::pow((q - 1) / (q + 1), 2);
    const double b = model.circumference_m / (kPi * (q + 1) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h))));
    const double a = q * b;
    auto ring_of = [&](const Points& raw, double per_metre) {
        return ring_from_outline(model, clean_outline(raw, per_metre, "ellipse"), std::nullopt, "ellipse");
    };
    const Points traced = ellipse(3000, a, b, 0.5);
    const TracedRing reference = ring_of(traced, 1);
    const TracedRing in_mm = ring_of(traced * 1e3, 1e-3);
    const TracedRing reversed = ring_of(clockwise(traced * 1e3), 1e-3);
    EXPECT_TRUE(reversed.report.turned_round);
    Points repeated(2, traced.cols() + 1);
    repeated << traced, traced.col(0);
    const TracedRing closed = ring_of(repeated, 1);
    EXPECT_EQ(closed.report.points_used, 3000);
    // Rounding: 1e3 and 1e-3 are not exact in binary; positions of 0.1 m to 1e-12 m.
    for (const TracedRing* r : {&in_mm, &reversed, &closed})
        EXPECT_LT((r->position - reference.position).cwiseAbs().maxCoeff(), 1e-12);

    // Other samplings: a polygon of steps at most h_max bends away from the curve by at most
    // h^2 kappa / 8 and shortens its arc by at most (h kappa)^2 / 24 relative, kappa <= a / b^2;
    // a particle at a fraction of the arc moves by at most those (the perimeter, position and
    // scale errors) over L, twice for the two samplings compared, and the projection onto exact
    // edges is a smooth map (its factor taken as 2).
    const double kappa = a / (b * b);
    for (const auto& [n, skew] : {std::pair{5000, -0.7}, std::pair{4000, 0.3}}) {
        const Points other = clockwise(ellipse(n, a, b, skew)) * 1e3;
        const TracedRing ring = ring_of(other, 1e-3);
        const double step = std::max(longest_step(traced), longest_step(other / 1e3));
        const double bound = 2 * 2 * (step * step * kappa / 8 + model.circumference_m * std::pow(step * kappa, 2) / 24);
        const double moved = (ring.position - reference.position).colwise().norm().maxCoeff();
        std::cout << n << " points: particles within " << moved * 1e6 << " um of the reference (bound "
                  << bound * 1e6 << " um)\n";
        EXPECT_LT(moved, bound);
        EXPECT_NEAR(ring.report.stored_energy_J, reference.report.stored_energy_J,
                    1e-3 * reference.report.stored_energy_J);
    }

    // The same particles give the same jump (to rounding of the start: 1e-9 of the apex).
    const Outcome jump = simulate({model, reference.position}, RunOptions{});
    const Outcome jump_mm = simulate({model, reversed.position}, RunOptions{});
    ASSERT_EQ(jump.status, RunStatus::ok);
    EXPECT_NEAR(jump_mm.apex_height_m, jump.apex_height_m, 1e-9 * jump.apex_height_m);
    EXPECT_GT(jump.apex_height_m, jump.start_height_m);
    EXPECT_NEAR(jump.stored_energy_J, reference.report.stored_energy_J, 1e-12);
}

// Smoothing by a Gaussian of width w over arc length shrinks a circle by exp(-w^2 / 2 R^2): the
// Gaussian's transform at the circle's wavenumber 1 / R. Sampled at w / 4 (points on the circle;
// the sampling's error exp(-2 pi^2 16) is nil) and cut at 5 w (the tail's weight, 6e-7 of the
// whole, moves the factor by less than that), it is right to 1e-6 relative.
TEST(Outline, SmoothingShrinksACircleAsTheGaussiansTransformSays) {
    for (double width : {5e-4, 2e-3, 5e-3}) {
        const Points smooth = smooth_outline(circle(5000), width, "circle");
        const Eigen::Vector2d centre(0, kRadius_m);
        const double expected = kRadius_m * std::exp(-width * width / (2 * kRadius_m * kRadius_m));
        for (int j = 0; j < smooth.cols(); j += 97)
            EXPECT_NEAR((smooth.col(j) - centre).norm(), expected, 1e-6 * kRadius_m) << width;
    }
    expect_input_error([] { smooth_outline(circle(100), 0.0, "c"); }, {"c: smoothing width 0 m", "positive"});
    expect_input_error([] { smooth_outline(circle(100), 0.1, "c"); }, {"eighth of the outline's perimeter"});
}

// A noisy trace (a circle with a ripple of 0.1 mm, 200 waves round) is 4 % longer than the ring:
// refused as it is; smoothed over w = 1 mm, it is the circle again but for what the Gaussian
// leaves of the ripple, exp(-(2 pi w / lambda)^2 / 2) of it, lambda its wavelength along the trace.
TEST(Outline, SmoothingTakesTheNoiseOutOfATrace) {
    const int n = 20000;
    Points noisy(2, n);
    for (int k = 0; k < n; ++k) {
        const double t = 2 * kPi * k / n, r = kRadius_m + 1e-4 * std::sin(200 * t);
        noisy.col(k) << r * std::sin(t), kRadius_m - r * std::cos(t);
    }
    const Model model = testing::paper_model(64);
    const Outline outline = clean_outline(noisy, 1, "noisy");
    expect_input_error([&] { ring_from_outline(model, outline, std::nullopt, "noisy"); },
                       {"noisy: the outline's perimeter is", "more than 2 %", "--smooth"});
    const double width = 1e-3;
    const TracedRing smooth = ring_from_outline(model, outline, width, "noisy");
    const TracedRing clean = ring_from_outline(model, clean_outline(circle(n), 1, "circle"), std::nullopt, "circle");
    const double wavelength = perimeter(outline.points) / 200;
    const double left = 1e-4 * std::exp(-0.5 * std::pow(2 * kPi * width / wavelength, 2));  // 6e-8 m
    // The circle's regular polygon has every particle at R_c; the smoothed trace's particles are
    // off by the ripple left, up to twice (the projection and the centre's shift).
    const Eigen::Vector2d c = smooth.position.rowwise().mean(), d = clean.position.rowwise().mean();
    for (int j = 0; j < 64; ++j)
        EXPECT_NEAR((smooth.position.col(j) - c).norm(), (clean.position.col(j) - d).norm(), 3 * left);
    // That ripple stores at most 1/2 k (4 delta / l)^2 N, delta twice what is left.
    EXPECT_LT(smooth.report.stored_energy_J,
              0.5 * model.k_bend * std::pow(8 * left / model.edge_length_m, 2) * model.particles);
    EXPECT_EQ(smooth.report.smooth_m, width);
    // The report's distance is to the outline given, ripple and all: at least its amplitude.
    EXPECT_GT(smooth.report.max_distance_m, 1e-4);
}

// A million points: read, checked (no crossing: not quadratic), resampled, measured in seconds;
// the result is the circle's regular polygon.
TEST(Outline, AMillionPointCircleResamplesToTheCircleInSeconds) {
    const int n = 1'000'000;
    const std::string path = write_csv("million.csv", circle(n, kRadius_m, 0.3), 1e3);
    const auto t0 = std::chrono::steady_clock::now();
    const Outline outline = read_outline_csv(path, "mm");
    const auto t1 = std::chrono::steady_clock::now();
    const Model model = testing::paper_model(64);
    const TracedRing ring = ring_from_outline(model, outline, std::nullopt, path);
    const auto t2 = std::chrono::steady_clock::now();
    const double read_s = std::chrono::duration<double>(t1 - t0).count();
    const double ring_s = std::chrono::duration<double>(t2 - t1).count();
    std::cout << "1e6 points: read and checked in " << read_s << " s, resampled and measured in " << ring_s << " s\n";
    EXPECT_EQ(ring.report.points_used, n);
    const double l = model.edge_length_m;
    const double vertex = l / (2 * std::sin(kPi / 64)), midpoint = l / (2 * std::tan(kPi / 64));
    EXPECT_NEAR(ring.report.max_distance_m, std::max(vertex - kRadius_m, kRadius_m - midpoint), 1e-9);
    EXPECT_LT(ring.report.stored_energy_J, 1e-16);
    // Generous for a loaded machine of 2 cores: a quadratic check would take minutes.
    EXPECT_LT(read_s + ring_s, 20.0);
    std::filesystem::remove(path);
}

TEST(Outline, BadOutlinesSayWhatIsWrong) {
    expect_input_error([] { clean_outline(circle(7), 1, "seven"); }, {"seven: 7 points", "at least 8"});
    Points repeats(2, 14);  // seven points, each twice
    for (int k = 0; k < 14; ++k) repeats.col(k) = circle(7).col(k / 2);
    expect_input_error([&] { clean_outline(repeats, 1, "r"); }, {"r: 7 distinct points (of 14)"});
    Points nan = circle(20);
    nan(1, 4) = std::nan("");
    expect_input_error([&] { clean_outline(nan, 1, "nan"); }, {"nan: point 4", "not a finite number"});
    // Three quarters of a circle: a trace that stops short of its start.
    Points open = circle(400).leftCols(300);
    expect_input_error([&] { clean_outline(open, 1, "arc"); }, {"arc: not a closed outline"});
    // A figure of eight crosses itself at the middle.
    Points eight(2, 400);
    for (int k = 0; k < 400; ++k) {
        const double t = 2 * kPi * (k + 0.5) / 400;  // no point at the crossing: edges cross
        eight.col(k) << 0.05 * std::sin(t), 0.03 * std::sin(2 * t);
    }
    expect_input_error([&] { clean_outline(eight, 1, "eight"); }, {"eight: the outline crosses itself"});
    EXPECT_FALSE(find_self_crossing(circle(1000)).has_value());
    EXPECT_TRUE(find_self_crossing(eight).has_value());
    expect_input_error([] { metres_per_unit("cm", "--units"); }, {"--units: unknown unit 'cm'", "m or mm"});

    // A perimeter off by more than 2 %: the diameter it fits; 1000 times: millimetres read as m.
    const Model model = testing::paper_model(64);
    expect_input_error([&] { ring_from_outline(model, clean_outline(circle(5000, 0.053), 1, "big"), std::nullopt, "big"); },
                       {"big: the outline's perimeter is 333", "circumference pi d is 314.159", "--diameter 0.106"});
    expect_input_error([&] { ring_from_outline(model, clean_outline(circle(500) * 1e3, 1, "mm"), std::nullopt, "mm"); },
                       {"--units mm"});
    // Within 2 %: scaled, and the factor said.
    const TracedRing scaled = ring_from_outline(model, clean_outline(circle(500, 0.0505), 1, "c"), std::nullopt, "c");
    EXPECT_NEAR(scaled.report.scale, 1 / 1.01, 1e-5);
    EXPECT_NE(scaled.report.notes.back().find("scaled by 0.990"), std::string::npos) << scaled.report.notes.back();
}

// make_scene: a .csv with `resample` is an outline (the report in the scene), without it the strict
// file of particles whose errors point to --resample and --units.
TEST(Outline, ScenesTakeOutlinesOnlyWhenAsked) {
    const Points traced = clockwise(ellipse(200, 0.0575, 0.0426, 0.0)) * 1e3;  // the trace
    const std::string path = write_csv("issue.csv", traced);
    SceneRequest request;
    request.shape = path;
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"--units mm"});
    request.units = "mm";
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"must be l", "--resample"});
    request.particles = 64;
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"has 200", "--resample"});
    request.particles.reset();
    request.resample = true;
    const Scene scene = make_scene(request, PhysicalConstants{});
    EXPECT_EQ(scene.model.particles, 64);
    EXPECT_EQ(resample_json(*scene.resample)["direction"], "clockwise, turned round");
    EXPECT_EQ(resample_json(*scene.resample)["points_in"], 200);
    EXPECT_NEAR(resample_json(*scene.resample)["stored_energy_J"].get<double>(), bending_energy(scene.model, scene.initial_position), 1e-15);
    request.particles = 128;
    EXPECT_EQ(make_scene(request, PhysicalConstants{}).initial_position.cols(), 128);
    request.units = "inch";
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"unknown unit 'inch'"});
    SceneRequest preset;
    preset.shape = "dish";
    preset.resample = true;
    expect_input_error([&] { make_scene(preset, PhysicalConstants{}); }, {"apply to a file of coordinates"});
    SceneRequest strict;
    strict.shape = path;
    strict.units = "mm";
    strict.smooth_m = 1e-3;
    expect_input_error([&] { make_scene(strict, PhysicalConstants{}); }, {"add --resample"});
    std::filesystem::remove(path);
}

// make_scene from coordinates already read (Python's array) builds the scene their file builds,
// resampled or strict, and names them by request.shape.
TEST(Outline, CoordinatesInMemoryMakeTheSceneOfTheirFile) {
    const Points traced = ellipse(200, 57.5, 42.6, 0.3);  // in mm
    const std::string path = write_csv("memory.csv", traced);
    SceneRequest file;
    file.shape = path;
    file.units = "mm";
    file.resample = true;
    SceneRequest memory = file;
    memory.shape = "the array";
    const Scene resampled = make_scene(file, PhysicalConstants{});
    const Scene from_memory = make_scene(traced, memory, PhysicalConstants{});
    EXPECT_EQ((from_memory.initial_position - resampled.initial_position).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(resample_json(*from_memory.resample), resample_json(*resampled.resample));
    // Its particles, strict: the same particles back, in metres.
    SceneRequest strict;
    strict.shape = "the array";
    const Scene particles = make_scene(resampled.initial_position, strict, PhysicalConstants{});
    EXPECT_EQ(particles.model.particles, 64);
    EXPECT_LT((particles.initial_position - resampled.initial_position).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_FALSE(particles.resample);
    expect_input_error([&] { make_scene(clockwise(resampled.initial_position), strict, PhysicalConstants{}); },
                       {"the array: the particles run clockwise"});
    std::filesystem::remove(path);
}

}  // namespace
}  // namespace ringjump
