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

// SALib's problem dict in place of "parameters": the same study, the same design.
TEST(Sensitivity, ASALibProblemDictIsTheParametersForm) {
    nlohmann::json d = small_study("sobol").document;
    d.erase("parameters");
    d["problem"] = nlohmann::json::parse(R"({"num_vars": 2, "names": ["k_bend", "bumps[0].width"],
                                             "bounds": [[0.5, 2.0], [0.05, 0.06]],
                                             "dists": ["unif", "unif"], "groups": null})");
    const Study from_problem = parse_study(d, "problem-form");
    nlohmann::json e = small_study("sobol").document;
    e["parameters"] = nlohmann::json::parse(R"([{"name": "k_bend", "lower": 0.5, "upper": 2.0},
                                                {"name": "bumps[0].width", "lower": 0.05, "upper": 0.06}])");
    const Study from_parameters = parse_study(e, "parameters-form");
    ASSERT_EQ(from_problem.parameters.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(from_problem.parameters[i].name, from_parameters.parameters[i].name);
        EXPECT_EQ(from_problem.parameters[i].lower, from_parameters.parameters[i].lower);
        EXPECT_EQ(from_problem.parameters[i].upper, from_parameters.parameters[i].upper);
        EXPECT_FALSE(from_problem.parameters[i].log_scale);
    }
    EXPECT_EQ(study_design(from_problem), study_design(from_parameters));
}

TEST(Sensitivity, BadProblemDictsSayWhatAndWhere) {
    auto fails = [](const std::string& problem, const std::string& fragment, bool keep_parameters = false) {
        nlohmann::json d = small_study("sobol").document;
        if (!keep_parameters) d.erase("parameters");
        d["problem"] = nlohmann::json::parse(problem);
        try {
            parse_study(d, "bad");
            ADD_FAILURE() << "no error for " << fragment;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
        }
    };
    const std::string good = R"("names": ["k_bend", "b_bend"], "bounds": [[0.5, 2], [1e-5, 4e-5]])";
    fails(R"({"num_vars": 2, )" + good + "}", "bad: (top): give 'parameters' or a SALib 'problem', not both", true);
    fails(R"({"num_vars": 3, )" + good + "}", "problem.names: 2 names, but num_vars is 3");
    fails(R"({"num_vars": 2, "names": ["k_bend", "b_bend"], "bounds": [[0.5, 2]]})", "problem.bounds: 1 bounds");
    fails(R"({"num_vars": 2, "groups": ["g", "g"], )" + good + "}", "problem.groups: groups are not supported");
    fails(R"({"num_vars": 2, "dists": ["unif", "norm"], )" + good + "}",
          "problem.dists[1]: 'norm': only uniform distributions ('unif')");
    fails(R"({"num_vars": 2, "names": ["k_bend", "stiffness"], "bounds": [[0.5, 2], [1, 2]]})", "stiffness");
    fails(R"({"num_vars": 2, "names": ["k_bend", "k_bend"], "bounds": [[0.5, 2], [1, 2]]})",
          "problem.names[1]: 'k_bend' is listed twice");
    fails(R"({"num_vars": 2, "names": ["k_bend", "b_bend"], "bounds": [[0.5, 2], [4e-5, 1e-5]]})",
          "problem.bounds[1]: lower must be below upper");
    fails(R"({"num_vars": 2, "names": ["k_bend", "b_bend"], "bounds": [[0.5, 2], [1e-5]]})",
          "problem.bounds[1]: expected [lower, upper]");
    fails(R"({"num_vars": 1, "names": ["particles"], "bounds": [[3, 64]]})", "particles must stay from 8");
    fails(R"({"num_vars": 2, "colour": 1, )" + good + "}", "problem.colour: unknown key");
    fails(R"({"num_vars": "2", )" + good + "}", "problem.num_vars");
    nlohmann::json neither = small_study("sobol").document;
    neither.erase("parameters");
    EXPECT_THROW(parse_study(neither, "bad"), InputError);
}

}  // namespace ringjump::optim
