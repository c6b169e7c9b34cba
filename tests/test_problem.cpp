#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "problem.hpp"

namespace ringjump {
namespace {

// The paper's numbers embedded in problems/paper.json are those of ../shared/paper.
TEST(Problem, EmbeddedPaperTablesMatchTheSharedCsv) {
    std::ifstream table1(std::string(RINGJUMP_SHARED_DIR) + "/paper/table1-heights.csv");
    std::ifstream table2(std::string(RINGJUMP_SHARED_DIR) + "/paper/table2-conversion.csv");
    ASSERT_TRUE(table1 && table2) << "../shared/paper not found at " << RINGJUMP_SHARED_DIR;
    const std::vector<PaperRow> rows = paper_table();
    ASSERT_EQ(rows.size(), 12u);
    std::string line;
    int matched = 0;
    while (std::getline(table1, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("shape", 0) == 0) continue;
        std::istringstream fields(line);
        std::string shape, level, total, experiment, simulation;
        std::getline(fields, shape, ',');
        std::getline(fields, level, ',');
        std::getline(fields, total, ',');
        std::getline(fields, experiment, ',');
        std::getline(fields, simulation, ',');
        for (const PaperRow& r : rows)
            if (r.shape == shape && r.level == std::stoi(level)) {
                EXPECT_DOUBLE_EQ(r.experiment_m, std::stod(experiment) * 1e-3);
                EXPECT_DOUBLE_EQ(r.paper_simulation_m, std::stod(simulation) * 1e-3);
                ++matched;
            }
    }
    EXPECT_EQ(matched, 12);
    matched = 0;
    while (std::getline(table2, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("shape", 0) == 0) continue;
        std::istringstream fields(line);
        std::string shape, level, total, conversion;
        std::getline(fields, shape, ',');
        std::getline(fields, level, ',');
        std::getline(fields, total, ',');
        std::getline(fields, conversion, ',');
        for (const PaperRow& r : rows)
            if (r.shape == shape && r.level == std::stoi(level)) {
                EXPECT_DOUBLE_EQ(r.paper_conversion, std::stod(conversion) * 1e-2);
                ++matched;
            }
    }
    EXPECT_EQ(matched, 12);
}

TEST(Problem, TheConversionWeightIsTheOneTableTwoImplies) {
    // NOTES item 3: Table II = h W / dU with one W for all rows, 63.8 mN within 1 %.
    for (const PaperRow& r : paper_table()) {
        const double weight = r.paper_conversion * r.stored_energy_J / r.paper_simulation_m;
        EXPECT_NEAR(weight, kPaperConversionWeight_N, 0.01 * kPaperConversionWeight_N)
            << r.shape << " level " << r.level;
    }
}

}  // namespace
}  // namespace ringjump
