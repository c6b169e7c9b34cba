#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <ringjump/sim/io/problem.hpp>

namespace ringjump {
namespace {

// Data rows of one of ../shared/paper's CSV tables, split at commas.
std::vector<std::vector<std::string>> csv_rows(const std::string& name) {
    std::ifstream in(std::string(RINGJUMP_SHARED_DIR) + "/paper/" + name);
    EXPECT_TRUE(in) << name << " not found at " << RINGJUMP_SHARED_DIR;
    std::vector<std::vector<std::string>> rows;
    std::string line, field;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("shape", 0) == 0) continue;
        std::istringstream fields(line);
        rows.emplace_back();
        while (std::getline(fields, field, ',')) rows.back().push_back(field);
    }
    return rows;
}

// The paper's numbers embedded in problems/paper.json are those of ../shared/paper.
TEST(Problem, EmbeddedPaperTablesMatchTheSharedCsv) {
    // The paper's CSV files sit beside the project (../shared), as in the workspace and in CI; a
    // clone on its own has nothing to compare with, and says so rather than failing.
    if (!std::filesystem::exists(std::string(RINGJUMP_SHARED_DIR) + "/paper/table1-heights.csv"))
        GTEST_SKIP() << "no paper tables at " << RINGJUMP_SHARED_DIR << "/paper to compare with";
    const std::vector<PaperRow> rows = paper_table();
    ASSERT_EQ(rows.size(), 12u);
    int matched = 0;
    for (const auto& f : csv_rows("table1-heights.csv"))  // shape, level, total, experiment, sim
        for (const PaperRow& r : rows)
            if (r.shape == f.at(0) && r.level == std::stoi(f.at(1))) {
                EXPECT_DOUBLE_EQ(r.experiment_m, std::stod(f.at(3)) * 1e-3);
                EXPECT_DOUBLE_EQ(r.paper_simulation_m, std::stod(f.at(4)) * 1e-3);
                ++matched;
            }
    EXPECT_EQ(matched, 12);
    matched = 0;
    for (const auto& f : csv_rows("table2-conversion.csv"))  // shape, level, total, percent
        for (const PaperRow& r : rows)
            if (r.shape == f.at(0) && r.level == std::stoi(f.at(1))) {
                EXPECT_DOUBLE_EQ(r.paper_conversion, std::stod(f.at(3)) * 1e-2);
                ++matched;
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
