// Sensitivity studies: a sharded study merged is exactly the unsharded one; designs and
// analyses do not depend on the thread count; bad study files are refused.

#include <gtest/gtest.h>
#include <omp.h>

#include <filesystem>

#include <ringjump/errors.hpp>
#include <ringjump/sensitivity.hpp>

namespace ringjump::optim {
namespace {

// Cheap scenes: the cup at N = 32, level 1, dt = 2e-5 s.
Study small_study(const std::string& method) {
    nlohmann::json d = nlohmann::json::parse(R"({
      "description": "test", "shape": "cup", "level": 1, "particles": 32, "dt_s": 2e-5,
      "points": 3, "base_samples": 4, "bootstrap": 20,
      "parameters": [{"name": "b_bend", "lower": 1e-5, "upper": 4e-5, "log": true},
                     {"name": "bumps[0].width", "lower": 0.05, "upper": 0.06}]})");
    d["method"] = method;
    return parse_study(d, "small-" + method);
}

TEST(Sensitivity, AShardedStudyMergedIsTheUnshardedOne) {
    for (const std::string method : {"sweep", "sobol"}) {
        SCOPED_TRACE(method);
        const Study study = small_study(method);
        const std::vector<StudyRow> whole = run_shard(study, 0, 1, false);
        const auto dir = std::filesystem::temp_directory_path() / ("ringjump-test-shards-" + method);
        std::filesystem::create_directories(dir);
        std::vector<std::string> parts;
        for (int shard = 0; shard < 3; ++shard) {
            parts.push_back((dir / ("part" + std::to_string(shard) + ".csv")).string());
            write_rows(parts.back(), study, run_shard(study, shard, 3, false));
        }
        Study merged_study;
        const std::vector<StudyRow> merged = merge_rows({parts[2], parts[0], parts[1]}, merged_study);
        ASSERT_EQ(merged.size(), whole.size());
        for (std::size_t r = 0; r < whole.size(); ++r) {
            EXPECT_EQ(merged[r].index, whole[r].index);
            EXPECT_EQ(merged[r].values, whole[r].values);
            EXPECT_EQ(merged[r].outputs.apex_height_m, whole[r].outputs.apex_height_m);
            EXPECT_EQ(merged[r].outputs.peak_ground_force_N, whole[r].outputs.peak_ground_force_N);
        }
        EXPECT_EQ(analyse(merged_study, merged), analyse(study, whole));
        // A missing part is refused.
        EXPECT_THROW(merge_rows({parts[0], parts[1]}, merged_study), InputError);
        std::filesystem::remove_all(dir);
    }
}

TEST(Sensitivity, SameNumbersOnOneAndTwoThreads) {
    const Study study = small_study("sobol");
    omp_set_num_threads(1);
    const nlohmann::json one = analyse(study, run_shard(study, 0, 1, false));
    omp_set_num_threads(2);
    const nlohmann::json two = analyse(study, run_shard(study, 0, 1, false));
    EXPECT_EQ(one, two);
}

TEST(Sensitivity, BadStudiesSayWhatAndWhere) {
    auto fails = [](const std::string& patch, const std::string& fragment) {
        nlohmann::json d = small_study("sweep").document.patch(nlohmann::json::parse(patch));
        try {
            parse_study(d, "bad");
            ADD_FAILURE() << "no error for " << fragment;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
        }
    };
    fails(R"([{"op": "replace", "path": "/method", "value": "magic"}])", "is not sweep, local, morris or sobol");
    fails(R"([{"op": "replace", "path": "/parameters/0/name", "value": "stiffness"}])", "stiffness");
    fails(R"([{"op": "replace", "path": "/parameters/0/lower", "value": -1}])", "a log range needs lower > 0");
    fails(R"([{"op": "add", "path": "/colour", "value": 1}])", "colour: unknown key");
    EXPECT_THROW(run_shard(small_study("sweep"), 3, 3, false), InputError);
}

}  // namespace
}  // namespace ringjump::optim
