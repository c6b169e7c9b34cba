// Calibration: known constants are recovered from synthetic measurements, within the reported
// uncertainty; data files with mistakes are refused with the file, line and what is wrong.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <omp.h>

#include <iostream>
#include <random>

#include <ringjump/calibration.hpp>
#include <ringjump/errors.hpp>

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

TEST(Calibration, UnknownParametersAreRefused) {
    const ModelSetup setup = make_setup(synthetic_rows(), 32, 2e-5);
    EXPECT_THROW(parameter_value(setup, "stiffness"), InputError);
    EXPECT_THROW(parameter_value(setup, "cap.width"), InputError);  // not in the data
    EXPECT_NO_THROW(parameter_value(setup, "dish.width"));
}

}  // namespace
}  // namespace ringjump::optim
