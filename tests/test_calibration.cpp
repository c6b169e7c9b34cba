// Calibration: known constants are recovered from synthetic measurements, within the reported
// uncertainty; data files with mistakes are refused with the file, line and what is wrong.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include <ringjump/optim/calibrate/calibration.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/scene.hpp>

namespace ringjump::optim {
namespace {

// Two shapes at three levels, N = 32 and dt = 2e-5 s so that a fit takes seconds.
std::vector<Measurement> synthetic_rows() {
    std::vector<Measurement> rows;
    for (const std::string shape : {"cup", "dish"})
        for (int level = 1; level <= 3; ++level) {
            Measurement m;
            m.shape = shape;
            m.level = level;
            m.stored_energy_J = level_energy(level);
            m.where = shape + " " + std::to_string(level);
            rows.push_back(m);
        }
    return rows;
}

// The heights the model gives at `truth`, with relative noise of `noise` (seeded) and sigma
// set to that noise.
std::vector<Measurement> measured(const ModelSetup& truth, double noise, unsigned seed) {
    std::vector<Measurement> rows = synthetic_rows();
    const auto heights = simulate_heights(truth, rows);
    std::mt19937_64 random(seed);
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (std::size_t r = 0; r < rows.size(); ++r) {
        if (!heights[r]) throw std::logic_error("the truth cannot simulate " + rows[r].where);
        const double sigma = std::max(noise, 1e-3) * *heights[r];
        rows[r].height_m = *heights[r] + noise * *heights[r] * gauss(random);
        rows[r].sigma_m = sigma;
    }
    return rows;
}

TEST(Calibration, RecoversKnownConstantsFromExactData) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.6 * parameter_value(start, "b_bend"));
    set_parameter(truth, "k_bend", 1.1 * parameter_value(start, "k_bend"));
    const std::vector<Measurement> data = measured(truth, 0.0, 1);
    CalibrationSettings settings;
    settings.parameters = {"b_bend", "k_bend"};
    const Fit fit = calibrate(start, data, settings);
    // Exact heights still carry the simulator's own noise: the apex moves in steps of about
    // 1e-3 as contact events cross step boundaries at this dt, which is why sigma is 1e-3 of the
    // height here. So the truth must lie within two of the reported deviations, and those must
    // be small: a few per cent for b_bend (elasticity about 0.06), well under one for k_bend.
    for (std::size_t i = 0; i < 2; ++i) {
        const double log_error = std::log(fit.values[i] / parameter_value(truth, fit.names[i]));
        std::cout << fit.names[i] << ": ln error " << log_error << ", reported sd " << fit.log_std_dev[i] << "\n";
        EXPECT_LE(std::abs(log_error), 2 * fit.log_std_dev[i]);
        EXPECT_LT(fit.log_std_dev[i], 0.03);
    }
    // The heights are matched to about 1e-3 (measured 1.05e-3 at worst): the apex moves in small
    // steps as contact events cross step boundaries at this coarse dt, which no fit removes.
    EXPECT_LT(fit.final_cost, 1e-2 * fit.initial_cost);
}

// With 1 % noise on every height: each recovered value lies within two of its reported
// standard deviations of the truth (95 % coverage), and those deviations are informative.
// (The bending constants are what the heights pin down; the ground's are nearly invisible in
// them, see results/calibration.md.)
TEST(Calibration, RecoversKnownConstantsWithinTheirReportedUncertainty) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.6 * parameter_value(start, "b_bend"));
    set_parameter(truth, "k_bend", 1.1 * parameter_value(start, "k_bend"));
    CalibrationSettings settings;
    settings.parameters = {"b_bend", "k_bend"};
    for (unsigned seed : {1u}) {
        SCOPED_TRACE(seed);
        const Fit fit = calibrate(start, measured(truth, 0.01, seed), settings);
        ASSERT_TRUE(fit.covariance_ok);
        for (std::size_t i = 0; i < 2; ++i) {
            const double truth_value = parameter_value(truth, fit.names[i]);
            const double log_error = std::log(fit.values[i] / truth_value);
            std::cout << fit.names[i] << ": fitted " << fit.values[i] << ", truth " << truth_value
                      << ", ln error " << log_error << ", reported sd " << fit.log_std_dev[i] << "\n";
            EXPECT_GT(fit.log_std_dev[i], 0);
            EXPECT_LT(fit.log_std_dev[i], 0.5);
            EXPECT_LE(std::abs(log_error), 2 * fit.log_std_dev[i]);
        }
    }
}

TEST(Calibration, FitsTheSameOnAnyThreadCount) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.6 * parameter_value(start, "b_bend"));
    const std::vector<Measurement> data = measured(truth, 0.02, 3);
    CalibrationSettings settings;
    settings.parameters = {"b_bend"};
    settings.max_iterations = 2;
    omp_set_num_threads(1);
    const Fit one = calibrate(start, data, settings);
    omp_set_num_threads(2);
    const Fit two = calibrate(start, data, settings);
    EXPECT_EQ(one.values, two.values);
    EXPECT_EQ(one.simulated_m, two.simulated_m);
}

// The synthetic rows at `truth`'s heights with sigma 5 % of each, as the paper's data by default.
std::vector<Measurement> at_five_percent(const ModelSetup& truth) {
    std::vector<Measurement> rows = measured(truth, 0.0, 1);
    for (Measurement& m : rows) m.sigma_m = kDefaultRelativeSigma * m.height_m;
    return rows;
}

// The ground damper hardly moves the heights: a prior alone sets it, at the prior's centre,
// and the fit converges (it ran to a bound without one).
TEST(Calibration, APriorAlonePullsAParameterTheDataCannotSeeToItsCentre) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    CalibrationSettings settings;
    settings.parameters = {"b_ground"};
    const double centre = 2 * parameter_value(start, "b_ground");
    settings.priors["b_ground"] = {0.1, centre};
    const Fit fit = calibrate(start, at_five_percent(start), settings);
    std::cout << "b_ground " << fit.values[0] << " (prior centre " << centre << "), " << fit.summary << "\n";
    EXPECT_EQ(fit.termination_type, "CONVERGENCE");
    EXPECT_NEAR(std::log(fit.values[0] / centre), 0, 0.02);
    EXPECT_EQ(fit.at_bound[0], "");
    ASSERT_EQ(fit.priors.size(), 1u);
    EXPECT_DOUBLE_EQ(*fit.priors.at("b_ground").centre, centre);
    EXPECT_NEAR(fit.chi2_prior, std::pow(std::log(fit.values[0] / centre) / 0.1, 2), 1e-12);
    // The posterior width is the prior's: the data add almost nothing.
    EXPECT_NEAR(fit.log_std_dev[0], 0.1, 0.01);
}

// With data that see the parameter, the fit lands where the precisions weigh the two (to first
// order): a prior as wide as the data's own deviation halfway between, a narrow one near its
// centre.
TEST(Calibration, APriorAndTheDataCombineByTheirPrecisions) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.6 * parameter_value(start, "b_bend"));
    const std::vector<Measurement> data = measured(truth, 0.01, 2);
    CalibrationSettings settings;
    settings.parameters = {"b_bend"};
    const Fit alone = calibrate(start, data, settings);
    const double x_data = std::log(alone.values[0] / alone.start[0]), sd_data = alone.log_std_dev[0];
    EXPECT_EQ(alone.at_bound[0], "");  // an interior fit is not flagged
    settings.priors["b_bend"] = {sd_data, std::nullopt};  // about the start value
    const Fit even = calibrate(start, data, settings);
    settings.priors["b_bend"] = {sd_data / 10, std::nullopt};
    const Fit narrow = calibrate(start, data, settings);
    const double x_even = std::log(even.values[0] / even.start[0]);
    const double x_narrow = std::log(narrow.values[0] / narrow.start[0]);
    std::cout << "ln(b_bend / start): data alone " << x_data << " +- " << sd_data << ", even prior " << x_even
              << " +- " << even.log_std_dev[0] << ", narrow prior " << x_narrow << "\n";
    EXPECT_NEAR(x_even, x_data / 2, 0.2 * x_data);
    EXPECT_NEAR(even.log_std_dev[0], sd_data / std::sqrt(2.0), 0.2 * sd_data);
    EXPECT_LT(std::abs(x_narrow), 0.05 * x_data);
    // The prior's residual is counted apart from the data's.
    EXPECT_NEAR(even.chi2_prior, std::pow(x_even / sd_data, 2), 1e-9);
    double chi2 = 0;
    for (std::size_t r = 0; r < data.size(); ++r)
        chi2 += std::pow((even.simulated_m[r] - data[r].height_m) / data[r].sigma_m, 2);
    EXPECT_NEAR(even.chi2, chi2, 1e-9 * chi2);
}

TEST(Calibration, AParameterEndingOnItsBoundIsFlagged) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.6 * parameter_value(start, "b_bend"));
    CalibrationSettings settings;
    settings.parameters = {"b_bend"};
    settings.bound_factor = 1.2;  // the truth lies beyond the upper bound
    const Fit fit = calibrate(start, measured(truth, 0.0, 1), settings);
    EXPECT_NEAR(fit.values[0], 1.2 * fit.start[0], 1e-6 * fit.start[0]);
    EXPECT_EQ(fit.at_bound[0], "upper");
}

// The saved fit: every constant, the free widths, and a posterior over the free parameters off
// their bounds only, with their block of the covariance.
TEST(Calibration, TheSavedFitHoldsWhatTheFitDetermined) {
    const std::vector<Measurement> data = paper_measurements();
    const ModelSetup start = make_setup(data, 32, 4e-5);
    Fit fit;
    fit.names = {"b_bend", "dish.width", "cap.width", "b_ground"};
    fit.start = {2e-5, 0.054, 0.045, 1000};
    fit.values = {7e-5, 0.08, 0.045, 50};
    fit.free = {true, true, false, true};
    fit.at_bound = {"", "", "", "lower"};
    fit.covariance_ok = true;
    fit.log_covariance = Eigen::MatrixXd::Zero(4, 4);
    fit.log_covariance << 0.18, 0.09, 0, 0.01,  //
        0.09, 0.05, 0, 0.02,                    //
        0, 0, 0, 0,                             //
        0.01, 0.02, 0, 9;
    fit.simulated_m.assign(data.size(), 0.5);
    const ConstantsFile file = fit_constants_file(start, fit, data, "the paper's");
    EXPECT_NEAR(file.constants.at("b_bend"), 7e-5, 1e-18);
    EXPECT_DOUBLE_EQ(file.constants.at("b_ground"), 50);  // fitted, if flagged
    EXPECT_EQ(file.constants.size(), constant_names().size());
    EXPECT_EQ(file.shape_widths, (std::map<std::string, double>{{"dish", 0.08}}));
    ASSERT_TRUE(file.posterior);
    EXPECT_EQ(file.posterior->parameters, (std::vector<std::string>{"b_bend", "dish.width"}));
    EXPECT_DOUBLE_EQ(file.posterior->covariance_log(0, 1), 0.09);
    EXPECT_DOUBLE_EQ(file.posterior->covariance_log(1, 1), 0.05);
    EXPECT_EQ(file.fit["left_out_of_posterior"], nlohmann::json({"cap.width", "b_ground"}));
    // What is saved reads back as a constants file.
    const ConstantsFile back = parse_constants_file(nlohmann::json::parse(constants_file_json(file).dump()), "saved");
    EXPECT_EQ(back.posterior->covariance_log, file.posterior->covariance_log);
}

// chi2 over the fitted rows only, from the heights as simulated; dof = fitted rows - free
// parameters (a width whose shape is all held out is held, not free); the covariance matrix of
// ln p with zeros for the held parameter and its diagonal the variances reported.
TEST(Calibration, ChiSquarePerDegreeOfFreedomIsAsDefined) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    ModelSetup truth = start;
    set_parameter(truth, "b_bend", 1.3 * parameter_value(start, "b_bend"));
    const std::vector<Measurement> data = measured(truth, 0.02, 4);
    CalibrationSettings settings;
    settings.parameters = {"b_bend", "dish.width", "cup.width"};
    settings.max_iterations = 3;
    const Fit fit = calibrate(start, data, settings, {0, 1, 2});  // the cup's rows left out
    EXPECT_EQ(fit.free, (std::vector<bool>{true, true, false}));
    double chi2 = 0;
    for (std::size_t r = 3; r < data.size(); ++r)
        chi2 += std::pow((fit.simulated_m[r] - data[r].height_m) / data[r].sigma_m, 2);
    EXPECT_NEAR(fit.chi2, chi2, 1e-9 * chi2);
    EXPECT_EQ(fit.dof, 3 - 2);
    EXPECT_NEAR(fit.chi2_per_dof, chi2, 1e-9 * chi2);
    EXPECT_EQ(fit.chi2_prior, 0);
    ASSERT_TRUE(fit.covariance_ok);
    ASSERT_EQ(fit.log_covariance.rows(), 3);
    ASSERT_EQ(fit.log_covariance.cols(), 3);
    for (Eigen::Index k = 0; k < 3; ++k) {
        EXPECT_EQ(fit.log_covariance(2, k), 0);
        EXPECT_EQ(fit.log_covariance(k, 2), 0);
    }
    for (Eigen::Index k = 0; k < 2; ++k)
        EXPECT_NEAR(std::sqrt(fit.log_covariance(k, k)), fit.log_std_dev[static_cast<std::size_t>(k)], 1e-12);
    EXPECT_NEAR(fit.log_covariance(0, 1), fit.log_covariance(1, 0), 1e-15);
    EXPECT_EQ(fit.identifiability.names, (std::vector<std::string>{"b_bend", "dish.width"}));
    EXPECT_EQ(fit.identifiability.directions.size(), 2u);

    // As many free parameters as rows, or more: no chi2 per degree.
    const std::vector<Measurement> one_row(data.begin() + 5, data.end());
    settings.parameters = {"b_bend", "dish.width"};
    settings.max_iterations = 1;
    const Fit few = calibrate(start, one_row, settings);
    EXPECT_EQ(few.dof, -1);
    EXPECT_TRUE(std::isnan(few.chi2_per_dof));
}

TEST(Calibration, IdentifiabilityFromAHandMadeJacobian) {
    Eigen::MatrixXd j(3, 2);
    j << 2, 0, 0, 1e-4, 0, 0;  // a seen by the data to 0.5 in ln a, b to 1e4
    const Identifiability id = identifiability_of(j, {"a", "b"});
    ASSERT_EQ(id.directions.size(), 2u);
    EXPECT_DOUBLE_EQ(id.directions[0].singular_value, 2);
    EXPECT_DOUBLE_EQ(id.directions[0].log_std_dev, 0.5);
    EXPECT_EQ(id.directions[0].combination, "1.00 ln a");
    EXPECT_TRUE(id.directions[0].determined);
    EXPECT_EQ(id.directions[1].combination, "1.00 ln b");
    EXPECT_FALSE(id.directions[1].determined);
    EXPECT_EQ(id.determined, 1);

    // One row, two parameters: their sum is seen, their difference is not (a null direction).
    Eigen::MatrixXd sum(1, 2);
    sum << 1.5, 1.5;
    const Identifiability s = identifiability_of(sum, {"a", "b"});
    ASSERT_EQ(s.directions.size(), 2u);
    EXPECT_EQ(s.directions[0].combination, "0.71 ln a + 0.71 ln b");
    EXPECT_TRUE(s.directions[0].determined);
    EXPECT_EQ(s.directions[1].singular_value, 0);
    EXPECT_FALSE(s.directions[1].determined);
    EXPECT_NEAR(s.directions[1].vector[0], -s.directions[1].vector[1], 1e-12);
}

// On heights good to 5 %, the bending damper is determined and the ground damper is not.
TEST(Calibration, IdentifiabilityAtTheStartSeparatesWhatTheDataSee) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    CalibrationSettings settings;
    const Identifiability id = identifiability(start, at_five_percent(start), {"b_bend", "b_ground"}, settings);
    ASSERT_EQ(id.directions.size(), 2u);
    for (const Direction& d : id.directions) std::cout << d.combination << ": s " << d.singular_value << "\n";
    EXPECT_GT(std::abs(id.directions[0].vector[0]), 0.9);  // mostly b_bend
    EXPECT_TRUE(id.directions[0].determined);
    EXPECT_GT(std::abs(id.directions[1].vector[1]), 0.9);  // mostly b_ground
    EXPECT_FALSE(id.directions[1].determined);
    EXPECT_EQ(id.determined, 1);
}

TEST(Calibration, TheDefaultSetFitsOnlyTheWidthsOfShapesTheDataName) {
    std::vector<Measurement> data = paper_measurements();
    EXPECT_EQ(default_parameters(data), CalibrationSettings{}.parameters);
    data.erase(std::remove_if(data.begin(), data.end(),
                              [](const Measurement& m) { return m.shape == "cup" || m.shape == "peanut"; }),
               data.end());
    EXPECT_EQ(default_parameters(data), (std::vector<std::string>{"b_bend", "cap.width", "dish.width"}));
}

TEST(Calibration, TheDefaultSetLeavesTheGroundDamperOut) {
    const CalibrationSettings settings;
    EXPECT_EQ(std::count(settings.parameters.begin(), settings.parameters.end(), "b_ground"), 0);
    EXPECT_EQ(settings.parameters.size(), 5u);
}

TEST(Calibration, BadPriorsAreRefused) {
    const ModelSetup start = make_setup(synthetic_rows(), 32, 2e-5);
    const std::vector<Measurement> data = at_five_percent(start);
    CalibrationSettings settings;
    settings.parameters = {"b_bend"};
    settings.priors["b_ground"] = {1.0, std::nullopt};
    EXPECT_THROW(
        try { calibrate(start, data, settings); } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("prior on b_ground: not a fitted parameter"), std::string::npos) << e.what();
            throw;
        },
        InputError);
    settings.priors.clear();
    settings.priors["b_bend"] = {0.0, std::nullopt};
    EXPECT_THROW(calibrate(start, data, settings), InputError);
}

void expect_data_error(const std::string& text, const std::string& fragment) {
    const std::string path = (std::filesystem::temp_directory_path() / "ringjump-test-data.csv").string();
    std::ofstream(path) << text;
    try {
        read_measurements(path);
        ADD_FAILURE() << "no error for: " << fragment;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
    std::filesystem::remove(path);
}

TEST(Calibration, BadDataSayWhatAndWhere) {
    expect_data_error("shape,level\ndish,3\n", "no column 'height_mm'");
    expect_data_error("level,height_mm\n3,1180\n", "no column 'shape'");
    expect_data_error("shape,height_mm\ndish,1180\n", "no column 'level' or 'stored_energy_J'");
    expect_data_error("shape,level,height_mm\nbowl,3,1180\n", "ringjump-test-data.csv:2: unknown shape 'bowl'");
    expect_data_error("shape,level,height_mm\ndish,3,-5\n", ":2: the measured height must be positive");
    expect_data_error("shape,level,height_mm\n# a comment\ndish,3,abc\n", ":3: column height_mm: 'abc' is not a number");
    expect_data_error("shape,level,height_mm\ndish,4,100\n", "level 4");
    expect_data_error("shape,level,stored_energy_J,height_mm\ndish,3,0.1,100\n", "a level or a stored_energy_J");
    expect_data_error("shape,level,height_mm\ndish,3\n", "2 fields, but the header has 3");
    expect_data_error("shape,level,height_mm,colour\ndish,3,1,red\n", "unknown column 'colour'");
    expect_data_error("shape,level,height_mm,sigma_mm\ndish,3,100,0\n", "sigma must be positive");
    expect_data_error("", "empty");
}

TEST(Calibration, ReadsAUsersDataFile) {
    const std::string path = (std::filesystem::temp_directory_path() / "ringjump-test-good.csv").string();
    std::ofstream(path) << "# my jumps\nshape,level,stored_energy_J,height_mm,sigma_mm\n"
                           "dish,3,,1180,20\ncap,,0.05,300,\n";
    const std::vector<Measurement> data = read_measurements(path);
    ASSERT_EQ(data.size(), 2u);
    EXPECT_DOUBLE_EQ(data[0].stored_energy_J, level_energy(3));
    EXPECT_DOUBLE_EQ(data[0].sigma_m, 0.020);
    EXPECT_DOUBLE_EQ(data[1].stored_energy_J, 0.05);
    EXPECT_DOUBLE_EQ(data[1].sigma_m, kDefaultRelativeSigma * 0.300);
    std::filesystem::remove(path);
}

// A JSON data file carries the ring the jumps were measured on (issue 17), its measurements the
// CSV's columns as keys under the same rules.
TEST(Calibration, AJsonDataFileCarriesItsRing) {
    const auto folder = std::filesystem::temp_directory_path() / "ringjump-test-json-data";
    std::filesystem::create_directories(folder / "shapes");
    std::ofstream(folder / "shapes" / "mine.json") << R"({"shape": {"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0]}})";
    std::ofstream(folder / "data.json") << R"({"description": "a 150 mm ring with a payload",
        "ring": {"diameter_m": 0.15, "mass_kg": 0.0069, "payloads": [{"at": 0.5, "mass_kg": 0.001}]},
        "measurements": [{"shape": "dish", "level": 3, "height_mm": 700, "sigma_mm": 20},
                         {"shape": "shapes/mine.json", "stored_energy_J": 0.05, "height_m": 0.3,
                          "description": "by hand"}]})";
    const MeasuredData data = read_data_file((folder / "data.json").string());
    ASSERT_EQ(data.measurements.size(), 2u);
    EXPECT_EQ(data.ring.diameter_m, 0.15);
    ASSERT_TRUE(data.ring.payloads);
    EXPECT_EQ(data.ring.payloads->at(0).mass_kg, 0.001);
    EXPECT_DOUBLE_EQ(data.measurements[0].stored_energy_J, level_energy(3));
    EXPECT_DOUBLE_EQ(data.measurements[0].sigma_m, 0.020);
    EXPECT_DOUBLE_EQ(data.measurements[1].height_m, 0.3);
    EXPECT_DOUBLE_EQ(data.measurements[1].sigma_m, kDefaultRelativeSigma * 0.3);
    EXPECT_EQ(data.measurements[1].shape, (folder / "shapes" / "mine.json").string());
    // The same rows as a CSV give the same measurements.
    std::ofstream(folder / "data.csv") << "shape,level,height_mm,sigma_mm\ndish,3,700,20\n";
    const std::vector<Measurement> csv = read_measurements((folder / "data.csv").string());
    EXPECT_EQ(csv[0].stored_energy_J, data.measurements[0].stored_energy_J);
    EXPECT_EQ(csv[0].height_m, data.measurements[0].height_m);
    EXPECT_EQ(csv[0].sigma_m, data.measurements[0].sigma_m);
    EXPECT_TRUE(read_data_file((folder / "data.csv").string()).ring.empty());

    auto expect_error = [&](const char* text, const char* needle) {
        std::ofstream(folder / "bad.json") << text;
        try {
            (void)read_data_file((folder / "bad.json").string());
            ADD_FAILURE() << "no error for " << text;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
        }
    };
    expect_error(R"({"measurements": []})", "no measurements");
    expect_error(R"({"ring": {}})", "missing key 'measurements'");
    expect_error(R"({"rings": {}, "measurements": []})", "rings: unknown key");
    expect_error(R"({"measurements": [{"shape": "dish", "level": "3", "height_mm": 1}]})", "measurements[0].level: expected a number");
    expect_error(R"({"measurements": [{"shape": "dish", "level": 4, "height_mm": 100}]})", "measurements[0]: column level");
    expect_error(R"({"measurements": [{"shape": "dish", "level": 3, "height": 100}]})", "measurements[0].height: unknown key");
    expect_error(R"({"measurements": [{"shape": "dish", "level": 3}]})", "measurements[0]: no measured height");
    expect_error(R"({"ring": {"payloads": [{"at": 2, "mass_kg": 0.001}]}, "measurements": [{"shape": "dish", "level": 3, "height_mm": 100}]})", "payloads[0].at");
    std::filesystem::remove_all(folder);
}

// A data row may name an outline file, beside the data file, in mm: it is resampled to the fit's
// particles once, and simulated as `simulate --resample` would.
TEST(Calibration, ARowMayNameATracedOutline) {
    const auto folder = std::filesystem::temp_directory_path() / "ringjump-test-traced";
    std::filesystem::create_directories(folder);
    {
        std::ofstream out(folder / "ellipse.csv");
        out << "x,y\n";
        for (int k = 0; k < 300; ++k) {  // clockwise, 1.35 : 1, perimeter 316 mm
            const double t = -2 * kPi * k / 300;
            out << 57.5 * std::cos(t) << ',' << 42.6 * std::sin(t) << '\n';
        }
    }
    std::ofstream(folder / "data.csv") << "shape,level,height_mm,units\nellipse.csv,,300,mm\ndish,1,560,\n";
    const std::vector<Measurement> data = read_measurements((folder / "data.csv").string());
    ASSERT_EQ(data.size(), 2u);
    EXPECT_EQ(data[0].shape, (folder / "ellipse.csv").string());
    EXPECT_EQ(data[0].units, "mm");
    EXPECT_TRUE(is_traced(data[0]));
    EXPECT_FALSE(is_traced(data[1]));
    const ModelSetup setup = make_setup(data, 32, 4e-5);
    ASSERT_EQ(setup.traced.count(data[0].shape), 1u);
    SceneRequest request;
    request.shape = data[0].shape;
    request.resample = true;
    request.units = "mm";
    request.particles = 32;
    const Scene scene = make_scene(request, PhysicalConstants{});
    EXPECT_EQ(setup.traced.at(data[0].shape).position, scene.initial_position);
    const auto heights = simulate_heights(setup, data);
    ASSERT_TRUE(heights[0].has_value());
    EXPECT_EQ(*heights[0], simulate(scene, setup.run).apex_height_m);
    // A tiny fit runs with it.
    CalibrationSettings settings;
    settings.parameters = {"b_bend"};
    settings.max_iterations = 1;
    const Fit fit = calibrate(setup, data, settings);
    EXPECT_EQ(fit.simulated_m.size(), 2u);
    // A shape file beside the data file is found from any working folder.
    std::ofstream(folder / "mine.json") << R"({"shape": {"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0]}})";
    std::ofstream(folder / "with-shape.csv") << "shape,level,height_mm\nmine.json,1,300\n";
    EXPECT_EQ(read_measurements((folder / "with-shape.csv").string())[0].shape, (folder / "mine.json").string());
    std::ofstream(folder / "bad.csv") << "shape,level,height_mm,units\nellipse.csv,3,300,mm\n";
    EXPECT_THROW(read_measurements((folder / "bad.csv").string()), InputError);
    std::filesystem::remove_all(folder);
}

TEST(Calibration, UnknownParametersAreRefused) {
    const ModelSetup setup = make_setup(synthetic_rows(), 32, 2e-5);
    EXPECT_THROW(parameter_value(setup, "stiffness"), InputError);
    EXPECT_THROW(parameter_value(setup, "cap.width"), InputError);  // not in the data
    EXPECT_NO_THROW(parameter_value(setup, "dish.width"));
}

}  // namespace
}  // namespace ringjump::optim
