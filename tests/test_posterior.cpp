// Constants files (strict reading, round trip, application), posterior sampling and predictions.

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/optim/sensitivity/sensitivity.hpp>

namespace ringjump {
namespace {

using Json = nlohmann::json;

ConstantsFile parse(const std::string& text) {
    return parse_constants_file(Json::parse(text), "fit.json");
}

void expect_refused(const std::string& text, const std::string& words) {
    try {
        (void)parse(text);
        ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        EXPECT_EQ(std::string(e.what()).rfind("fit.json: ", 0), 0u) << e.what();
    }
}

const char* kFit = R"({"constants": {"b_bend": 4e-5, "b_ground": 500},
  "shapes": {"dish": {"width": 0.06}},
  "posterior": {"parameters": ["b_bend", "dish.width"],
                "covariance_log": [[0.09, 0.012], [0.012, 0.004]]}})";

TEST(ConstantsFile, AHandWrittenSetOfValuesIsEnough) {
    const ConstantsFile f = parse(R"({"constants": {"b_bend": 3e-5}})");
    const PhysicalConstants c = apply_constants(f);
    EXPECT_DOUBLE_EQ(constant_value(c, "b_bend"), 3e-5);
    // What the file leaves out stays as given.
    EXPECT_DOUBLE_EQ(constant_value(c, "k_ground"), constant_value(PhysicalConstants{}, "k_ground"));
    EXPECT_FALSE(f.posterior);
}

TEST(ConstantsFile, EveryMistakeIsRefusedSayingWhere) {
    expect_refused(R"({"constant": {"b_bend": 3e-5}})", "unknown key");
    expect_refused(R"({"shapes": {}})", "missing key 'constants'");
    expect_refused(R"({"constants": {"b_bnd": 3e-5}})", "constants.b_bnd: unknown constant");
    expect_refused(R"({"constants": {"b_bend": -1}})", "must not be negative");
    expect_refused(R"({"constants": {"k_bend": 0}})", "non-physical");
    expect_refused(R"({"constants": {"b_bend": "3e-5"}})", "expected a number");
    expect_refused(R"({"constants": {}, "shapes": {"dish": {"width": 2}}})", "shapes.dish.width");
    expect_refused(R"({"constants": {"b_bend": 3e-5}, "posterior": {"parameters": ["b_bend", "cap.width"],
                      "covariance_log": [[1, 0], [0, 1]]}})", "'cap.width' has no value");
    expect_refused(R"({"constants": {"b_bend": 3e-5}, "posterior": {"parameters": ["b_bend"],
                      "covariance_log": [[1, 0], [0, 1]]}})", "2 rows for 1 parameters");
    expect_refused(R"({"constants": {"b_bend": 3e-5, "b_ground": 9}, "posterior": {"parameters": ["b_bend", "b_ground"],
                      "covariance_log": [[1, 0.5], [0.4, 1]]}})", "not symmetric");
    expect_refused(R"({"constants": {"b_bend": 3e-5, "b_ground": 9}, "posterior": {"parameters": ["b_bend", "b_ground"],
                      "covariance_log": [[1, 2], [2, 1]]}})", "not positive semi-definite");
    expect_refused(R"({"constants": {"b_bend": 3e-5}, "posterior": {"parameters": ["b_bend", "b_bend"],
                      "covariance_log": [[1, 0], [0, 1]]}})", "listed twice");
    expect_refused(R"({"constants": {"b_bend": 0}, "posterior": {"parameters": ["b_bend"],
                      "covariance_log": [[1]]}})", "must be positive");
}

TEST(ConstantsFile, WhatIsWrittenReadsBackTheSame) {
    const ConstantsFile f = parse(kFit);
    const ConstantsFile g = parse_constants_file(Json::parse(constants_file_json(f).dump()), "again");
    EXPECT_EQ(g.constants, f.constants);
    EXPECT_EQ(g.shape_widths, f.shape_widths);
    ASSERT_TRUE(g.posterior);
    EXPECT_EQ(g.posterior->parameters, f.posterior->parameters);
    EXPECT_EQ(g.posterior->covariance_log, f.posterior->covariance_log);
}

TEST(ConstantsFile, AFittedWidthBuildsTheShapeAsTheFitDid) {
    SceneRequest request;
    request.shape = "dish";
    request.level = 3;
    request.shape_widths = {{"dish", 0.06}, {"cap", 0.03}};
    const Scene fitted = make_scene(request, PhysicalConstants{});
    ShapeProblem dish = preset_problem("dish");
    for (CurvatureProfile::Bump& b : dish.spec.profile.bumps) b.width = 0.06;
    SceneRequest plain;
    plain.shape = "dish";
    plain.level = 3;
    const Scene by_hand = make_scene(dish, plain, PhysicalConstants{});
    EXPECT_EQ(fitted.initial_position, by_hand.initial_position);
    EXPECT_NE(fitted.initial_position, make_scene(plain, PhysicalConstants{}).initial_position);
}

TEST(Posterior, SamplesHaveTheFilesMeanAndCovarianceInLogSpace) {
    const ConstantsFile f = parse(kFit);
    constexpr int n = 20000;
    const std::vector<optim::ModelSample> samples = optim::sample_posterior(f, n, 7);
    Eigen::MatrixXd log_values(n, 2);
    for (int i = 0; i < n; ++i) {
        log_values(i, 0) = std::log(constant_value(samples[i].constants, "b_bend"));
        log_values(i, 1) = std::log(samples[i].shape_widths.at("dish"));
        // What the posterior leaves out is the file's value in every sample.
        EXPECT_DOUBLE_EQ(samples[i].constants.ground_damping_Ns_per_m, 500);
    }
    const Eigen::RowVectorXd mean = log_values.colwise().mean();
    const Eigen::MatrixXd centred = log_values.rowwise() - mean;
    const Eigen::MatrixXd covariance = centred.transpose() * centred / (n - 1);
    const Eigen::MatrixXd& expected = f.posterior->covariance_log;
    // Four standard errors of a mean (sigma / sqrt n) and of a covariance entry.
    EXPECT_NEAR(mean(0), std::log(4e-5), 4 * std::sqrt(0.09 / n));
    EXPECT_NEAR(mean(1), std::log(0.06), 4 * std::sqrt(0.004 / n));
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
            const double se = std::sqrt((expected(a, a) * expected(b, b) + expected(a, b) * expected(a, b)) / n);
            EXPECT_NEAR(covariance(a, b), expected(a, b), 4 * se) << a << "," << b;
        }
}

TEST(Posterior, ADirectionTheFitDidNotDetermineIsNotSampled) {
    // ln b_bend and ln b_ground move together exactly: rank one.
    const ConstantsFile f = parse(R"({"constants": {"b_bend": 4e-5, "b_ground": 500},
        "posterior": {"parameters": ["b_bend", "b_ground"], "covariance_log": [[0.04, 0.04], [0.04, 0.04]]}})");
    for (const optim::ModelSample& s : optim::sample_posterior(f, 50, 3)) {
        const double a = std::log(constant_value(s.constants, "b_bend") / 4e-5);
        const double b = std::log(s.constants.ground_damping_Ns_per_m / 500);
        EXPECT_NEAR(a, b, 1e-12);
    }
}

TEST(Posterior, TheSeedAloneFixesTheDraws) {
    const ConstantsFile f = parse(kFit);
    const auto a = optim::sample_posterior(f, 20, 11), b = optim::sample_posterior(f, 20, 11),
               c = optim::sample_posterior(f, 20, 12);
    for (int i = 0; i < 20; ++i) {
        EXPECT_EQ(a[i].constants.bend_damping_Nm2s, b[i].constants.bend_damping_Nm2s);
        EXPECT_EQ(a[i].shape_widths, b[i].shape_widths);
        EXPECT_NE(a[i].constants.bend_damping_Nm2s, c[i].constants.bend_damping_Nm2s);
    }
    EXPECT_THROW((void)optim::sample_posterior(f, 0, 1), InputError);
}

TEST(Posterior, QuantilesInterpolateBetweenOrderedValues) {
    const std::vector<double> v = {1, 2, 3, 4};
    EXPECT_DOUBLE_EQ(optim::quantile_of_sorted(v, 0), 1);
    EXPECT_DOUBLE_EQ(optim::quantile_of_sorted(v, 1), 4);
    EXPECT_DOUBLE_EQ(optim::quantile_of_sorted(v, 0.5), 2.5);
    EXPECT_DOUBLE_EQ(optim::quantile_of_sorted(v, 0.1), 1.3);  // position 0.3 between 1 and 2
    EXPECT_DOUBLE_EQ(optim::quantile_of_sorted({5}, 0.7), 5);
    EXPECT_THROW((void)optim::quantile_of_sorted(v, 1.5), InputError);
}

SceneRequest small_dish() {
    SceneRequest r;
    r.shape = "dish";
    r.level = 1;
    r.particles = 32;
    return r;
}

TEST(Predict, WithoutAPosteriorEverySampleIsTheNominalJump) {
    optim::PredictSettings settings;
    settings.samples = 4;
    settings.run.dt_s = 4e-5;
    const optim::Prediction p = optim::predict(small_dish(), parse(R"({"constants": {"b_bend": 3e-5}})"), settings);
    ASSERT_EQ(p.apex_m.size(), 4u);
    for (double h : p.apex_m) EXPECT_EQ(h, p.nominal_m);
    EXPECT_EQ(p.std_m, 0);
    EXPECT_EQ(p.q05_m, p.nominal_m);
}

TEST(Predict, TheSameNumbersOnOneThreadAndTwo) {
    optim::PredictSettings settings;
    settings.samples = 12;
    settings.seed = 5;
    settings.quantile = 0.1;
    settings.run.dt_s = 4e-5;
    const ConstantsFile f = parse(kFit);
    const int before = omp_get_max_threads();
    omp_set_num_threads(1);
    const optim::Prediction one = optim::predict(small_dish(), f, settings);
    omp_set_num_threads(2);
    const optim::Prediction two = optim::predict(small_dish(), f, settings);
    omp_set_num_threads(before);
    EXPECT_EQ(one.apex_m, two.apex_m);
    EXPECT_EQ(one.mean_m, two.mean_m);
    EXPECT_EQ(*one.quantile_m, *two.quantile_m);
    // The samples differ, and the statistics are those of the samples.
    EXPECT_GT(one.std_m, 0);
    EXPECT_LE(one.q05_m, one.q50_m);
    EXPECT_LE(one.q50_m, one.q95_m);
    std::vector<double> sorted = one.apex_m;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_DOUBLE_EQ(one.q50_m, 0.5 * (sorted[5] + sorted[6]));
    double sum = 0;
    for (double h : one.apex_m) sum += h;
    EXPECT_DOUBLE_EQ(one.mean_m, sum / 12);
    // The spread is the samples' standard deviation, with Bessel's divisor n - 1 (an estimate of
    // the posterior's from 12 draws; divisor n is 4 % low here).
    double squares = 0;
    for (double h : one.apex_m) squares += (h - one.mean_m) * (h - one.mean_m);
    EXPECT_NEAR(one.std_m, std::sqrt(squares / 11), 1e-12 * one.std_m);
}

// A traced outline is read and resampled once; each draw jumps it with its own constants, as a
// simulate of the same file with those constants would.
TEST(Predict, ATracedOutlineIsEachDrawsOwnJump) {
    const auto path = std::filesystem::temp_directory_path() / "ringjump-test-predict-outline.csv";
    {
        std::ofstream out(path);
        out << "x,y\n";
        for (int k = 0; k < 200; ++k) {  // an ellipse, 1.35 : 1, perimeter 316 mm
            const double t = 2 * kPi * k / 200;
            out << 57.5 * std::cos(t) << ',' << 42.6 * std::sin(t) << '\n';
        }
    }
    SceneRequest request;
    request.shape = path.string();
    request.resample = true;
    request.units = "mm";
    request.particles = 32;
    optim::PredictSettings settings;
    settings.samples = 4;
    settings.seed = 3;
    settings.run.dt_s = 4e-5;
    const ConstantsFile f = parse(kFit);
    const optim::Prediction p = optim::predict(request, f, settings);
    const std::vector<optim::ModelSample> samples = optim::sample_posterior(f, 4, 3);
    ASSERT_EQ(p.apex_m.size(), 4u);
    for (int i = 0; i < 4; ++i)
        EXPECT_EQ(p.apex_m[static_cast<std::size_t>(i)],
                  simulate(make_scene(request, samples[static_cast<std::size_t>(i)].constants), settings.run).apex_height_m);
    EXPECT_GT(p.std_m, 0);
    std::filesystem::remove(path);
}

TEST(Predict, MoreBendingDampingLowersThePrediction) {
    optim::PredictSettings settings;
    settings.samples = 1;
    settings.run.dt_s = 4e-5;
    const double low = optim::predict(small_dish(), parse(R"({"constants": {"b_bend": 1e-5}})"), settings).nominal_m;
    const double high = optim::predict(small_dish(), parse(R"({"constants": {"b_bend": 1e-4}})"), settings).nominal_m;
    EXPECT_GT(low, high);
}

TEST(StudyRanges, ARangeInSigmasComesFromTheFilesPosterior) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ringjump-study-sigmas";
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "fit.json") << kFit;
    const Json study = Json::parse(R"({"shape": "dish", "level": 1, "particles": 32, "method": "sweep",
        "points": 3, "constants": "fit.json",
        "parameters": [{"name": "b_bend", "sigmas": 2}, {"name": "k_ground", "lower": 5e5, "upper": 2e6}]})");
    const optim::Study s = optim::parse_study(study, (dir / "study.json").string());
    EXPECT_NEAR(s.parameters[0].lower, 4e-5 * std::exp(-2 * 0.3), 1e-18);
    EXPECT_NEAR(s.parameters[0].upper, 4e-5 * std::exp(2 * 0.3), 1e-18);
    EXPECT_TRUE(s.parameters[0].log_scale);
    // The nominal point is the file's: the other parameters' runs use its b_bend and the fitted
    // dish width.
    EXPECT_DOUBLE_EQ(constant_value(s.constants, "b_bend"), 4e-5);
    EXPECT_DOUBLE_EQ(s.shape_problem.spec.profile.bumps[0].width, 0.06);
    EXPECT_EQ(s.document["constants"], (dir / "fit.json").string());

    Json no_posterior = study;
    no_posterior.erase("constants");
    EXPECT_THROW((void)optim::parse_study(no_posterior, (dir / "study.json").string()), InputError);
    Json both = study;
    both["parameters"][0]["lower"] = 1e-5;
    EXPECT_THROW((void)optim::parse_study(both, (dir / "study.json").string()), InputError);
    std::filesystem::remove_all(dir);
}

// A level-1 Fourier problem at N = 32 and a coarse step, robust over the fit in `fit_path`.
Json robust_problem(const std::string& statistic) {
    Json d = Json::parse(R"({"objective": "height", "level": 1, "particles": 32,
        "shape": {"basis": "fourier", "cosines": [-1.0, 0.1, 0.0], "sines": [0.0, 0.0, 0.0]},
        "variables": [{"names": ["cosines[1]", "cosines[2]"], "lower": -0.5, "upper": 0.5}],
        "search": {"global": "cmaes", "local": "none", "evaluations": 10, "starts": 1},
        "simulation": {"dt_s": 4e-5},
        "robust": {"samples": 6, "seed": 2}})");
    d["robust"]["statistic"] = statistic;
    if (statistic == "quantile") d["robust"]["q"] = 0.25;
    return d;
}

struct FitFile {
    std::filesystem::path path;
    // Named after the test: ctest runs tests side by side.
    explicit FitFile(const std::string& text, const std::string& name = "fit.json")
        : path(std::filesystem::temp_directory_path() /
               (std::string("ringjump-") + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "-" + name)) {
        std::ofstream(path) << text;
    }
    ~FitFile() { std::filesystem::remove(path); }
};

TEST(RobustDesign, TheScoreIsThePredictionsStatisticOverTheSameDraws) {
    const FitFile fit(R"({"constants": {"b_bend": 4e-5, "b_ground": 500},
        "posterior": {"parameters": ["b_bend", "b_ground"], "covariance_log": [[0.3, 0.0], [0.0, 0.5]]}})");
    for (const std::string statistic : {"mean", "quantile"}) {
        const optim::OptimizeProblem problem =
            optim::parse_optimize_problem(robust_problem(statistic), "robust.json", PhysicalConstants{}, fit.path.string());
        const Eigen::VectorXd x = problem.objective.start();
        const optim::Evaluation e = optim::evaluate(problem.objective, x);
        ASSERT_TRUE(e.valid) << statistic;
        // predict draws the same samples with the same seed: common random numbers.
        const std::filesystem::path shape = fit.path.string() + ".shape.json";
        Json shape_file = {{"particles", 32}, {"stored_energy_J", level_energy(1)},
                           {"shape", profile_to_json(problem.objective.spec_at(x).profile)}};
        std::ofstream(shape) << shape_file.dump();
        optim::PredictSettings settings;
        settings.samples = 6;
        settings.seed = 2;
        settings.quantile = 0.25;
        settings.run.dt_s = 4e-5;
        SceneRequest request;
        request.shape = shape.string();
        const optim::Prediction p = optim::predict(request, read_constants_file(fit.path.string()), settings);
        std::filesystem::remove(shape);
        EXPECT_EQ(e.draw_goals, p.apex_m);
        EXPECT_DOUBLE_EQ(e.score, statistic == "mean" ? p.mean_m : *p.quantile_m) << statistic;
        // The nominal model is the fit's: the outcome reported beside is at the fitted values.
        EXPECT_DOUBLE_EQ(e.outcome.apex_height_m, p.nominal_m);
    }
}

TEST(RobustDesign, DrawsAtTheNominalValuesGiveThePlainScore) {
    const FitFile fit(R"({"constants": {"b_bend": 4e-5},
        "posterior": {"parameters": ["b_bend"], "covariance_log": [[0.0]]}})");
    const optim::OptimizeProblem robust =
        optim::parse_optimize_problem(robust_problem("quantile"), "robust.json", PhysicalConstants{}, fit.path.string());
    Json plain_document = robust_problem("quantile");
    plain_document.erase("robust");
    PhysicalConstants fitted;
    set_constant(fitted, "b_bend", 4e-5);
    const optim::OptimizeProblem plain = optim::parse_optimize_problem(plain_document, "plain.json", fitted);
    const Eigen::VectorXd x = plain.objective.start();
    // exp(ln b) is b to rounding, and so the apex to about the same.
    EXPECT_NEAR(optim::evaluate(robust.objective, x).score, optim::evaluate(plain.objective, x).score, 1e-9);
    // The checkpoint's fingerprint tells a robust search from a plain one.
    EXPECT_NE(robust.search.fingerprint, plain.search.fingerprint);
}

TEST(RobustDesign, TheSameScoreOnOneThreadAndTwo) {
    const FitFile fit(R"({"constants": {"b_bend": 4e-5, "b_ground": 500},
        "posterior": {"parameters": ["b_bend", "b_ground"], "covariance_log": [[0.3, 0.1], [0.1, 0.5]]}})");
    const optim::OptimizeProblem problem =
        optim::parse_optimize_problem(robust_problem("quantile"), "robust.json", PhysicalConstants{}, fit.path.string());
    const int before = omp_get_max_threads();
    omp_set_num_threads(1);
    const optim::SearchResult one = optim::search(problem.objective, problem.search);
    omp_set_num_threads(2);
    const optim::SearchResult two = optim::search(problem.objective, problem.search);
    omp_set_num_threads(before);
    EXPECT_EQ(one.best_x, two.best_x);
    EXPECT_EQ(one.best.score, two.best.score);
}

TEST(RobustDesign, AProblemThatCannotBeDrawnIsRefusedSayingWhy) {
    const FitFile no_posterior(R"({"constants": {"b_bend": 4e-5}})", "no-posterior.json");
    const FitFile fit(R"({"constants": {"b_bend": 4e-5}, "posterior": {"parameters": ["b_bend"], "covariance_log": [[0.1]]}})");
    auto refused = [](const Json& d, const std::string& file, const std::string& words) {
        try {
            (void)optim::parse_optimize_problem(d, "robust.json", PhysicalConstants{}, file);
            ADD_FAILURE() << "accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        }
    };
    refused(robust_problem("mean"), "", "name the fit");
    refused(robust_problem("mean"), no_posterior.path.string(), "has no posterior");
    Json q_with_mean = robust_problem("mean");
    q_with_mean["robust"]["q"] = 0.2;
    refused(q_with_mean, fit.path.string(), "robust.q");
    Json typo = robust_problem("mean");
    typo["robust"]["sample"] = 3;
    refused(typo, fit.path.string(), "robust.sample: unknown key");
    Json median = robust_problem("median");
    refused(median, fit.path.string(), "is not mean or quantile");
}

}  // namespace
}  // namespace ringjump
