// Sensitivity studies: a sharded study merged is exactly the unsharded one; designs and
// analyses do not depend on the thread count; bad study files are refused; SALib's problem dict
// and design files (export, import, the Ishigami round trip) work as SALib's users expect.

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/optim/sensitivity/sensitivity.hpp>
#include <ringjump/optim/sensitivity/sensitivity_methods.hpp>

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

TEST(Sensitivity, APointWithoutAStepRunsAtItsOwnDefaultStep) {
    // A sweep of b_bend into heavy damping, no dt_s: each point at default_time_step of its own
    // model (shorter at b_bend = 1e-3), as `ringjump simulate` would run it.
    nlohmann::json d = nlohmann::json::parse(R"({
      "description": "test", "shape": "cup", "level": 1, "particles": 32, "method": "sweep",
      "points": 2, "parameters": [{"name": "b_bend", "lower": 2e-5, "upper": 1e-3, "log": true},
                                  {"name": "dt_s", "lower": 1e-5, "upper": 2e-5}]})");
    const Study study = parse_study(d, "own-step");
    EXPECT_FALSE(study.dt_s.has_value());
    const Eigen::MatrixXd design = study_design(study);
    ASSERT_EQ(design.rows(), 4);
    PhysicalConstants heavy;
    set_constant(heavy, "b_bend", 1e-3);
    const Scene scene = make_scene(SceneRequest{"cup", std::nullopt, 1, 32, {}}, heavy);
    ASSERT_LT(default_time_step(scene.model), 0.5 * kDefaultTimeStep_s);
    // Row 1: b_bend at its upper end, dt_s at its base, the paper model's default step.
    EXPECT_DOUBLE_EQ(design(1, 0), 1e-3);
    EXPECT_DOUBLE_EQ(design(1, 1), default_time_step(make_model(PhysicalConstants{}, 32)));
    // The point's own run leaves dt_s to its model when only b_bend varies.
    Study only_damping = study;
    only_damping.parameters.pop_back();
    Eigen::VectorXd point(1);
    point << 1e-3;
    const StudyOutputs out = run_point(only_damping, point);
    ASSERT_TRUE(out.ok) << out.failure;
    EXPECT_EQ(out.apex_height_m, simulate(scene, RunOptions{}).apex_height_m);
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

namespace {

// A scratch folder, emptied first.
std::filesystem::path scratch(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("ringjump-test-" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

std::vector<std::string> names_of(const Study& study) {
    std::vector<std::string> names;
    for (const StudyParameter& p : study.parameters) names.push_back(p.name);
    return names;
}

// `study`'s document with "design": FILE (the design's sizes come from the file), parsed as a
// study file in `dir`.
Study with_design(const Study& study, const std::filesystem::path& dir, const std::string& file,
                  const std::string& patch = "[]") {
    nlohmann::json d = study.document.patch(nlohmann::json::parse(patch));
    d.erase("base_samples");
    d.erase("trajectories");
    d["design"] = file;
    return parse_study(d, (dir / "study-imported.json").string());
}

void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& fragments) {
    try {
        f();
        ADD_FAILURE() << "no error for " << fragments.back();
    } catch (const InputError& e) {
        for (const std::string& fragment : fragments)
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
}

}  // namespace

// A study's design exported and imported back is the same design, bitwise; sharded runs of the
// imported study merge, and its analysis is that of the native one.
TEST(Sensitivity, AnExportedDesignImportsAsTheSameStudy) {
    const auto dir = scratch("design");
    const Study native = small_study("sobol");
    const Eigen::MatrixXd design = study_design(native);
    write_design_file((dir / "design.txt").string(), names_of(native), design);
    std::ifstream in(dir / "design.txt");
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "# b_bend bumps[0].width");

    // Relative to the study file's folder, wherever the program runs.
    const Study imported = with_design(native, dir, "design.txt", R"([{"op": "remove", "path": "/parameters/0/log"}])");
    EXPECT_EQ(imported.base_samples, native.base_samples);
    EXPECT_EQ(study_design(imported), design);
    EXPECT_EQ(imported.document["design"], (dir / "design.txt").string());

    std::vector<std::string> parts;
    for (int shard = 0; shard < 2; ++shard) {
        parts.push_back((dir / ("part" + std::to_string(shard) + ".csv")).string());
        write_rows(parts.back(), imported, run_shard(imported, shard, 2, false), shard, 2);
    }
    Study merged_study;
    const std::vector<StudyRow> merged = merge_rows(parts, merged_study);
    EXPECT_EQ(merged_study.design_file, imported.design_file);
    ASSERT_EQ(merged.size(), static_cast<std::size_t>(design.rows()));
    const nlohmann::json a = analyse(merged_study, merged), b = analyse(native, merged);
    for (const char* key : {"S1", "S1_conf", "ST", "ST_conf", "S2", "S2_conf"}) EXPECT_EQ(a[key], b[key]) << key;

    // A design file changed after the runs no longer matches their rows.
    std::string text;
    {
        std::ifstream again(dir / "design.txt");
        std::ostringstream whole;
        whole << again.rdbuf();
        text = whole.str();
    }
    const auto first = text.find('\n') + 1;
    text[first + 2] = text[first + 2] == '1' ? '2' : '1';  // a digit of row 0, value 1
    write_text(dir / "design.txt", text);
    EXPECT_THROW(merge_rows(parts, merged_study), InputError);
    std::filesystem::remove_all(dir);
}

TEST(Sensitivity, BadDesignFilesNameTheFileAndLine) {
    const auto dir = scratch("bad-design");
    const Study native = small_study("sobol");  // 2 parameters, 4 base samples
    const std::string linear = R"([{"op": "remove", "path": "/parameters/0/log"}])";
    const std::string file = (dir / "d.txt").string();
    auto rows = [](int n, const std::string& row) {
        std::string t = "# b_bend bumps[0].width\n";
        for (int i = 0; i < n; ++i) t += row + "\n";
        return t;
    };
    const std::string ok = "2e-05 0.055";
    write_text(file, rows(12, ok));  // N = 2 at 2k + 2 = 6 rows a block
    EXPECT_EQ(with_design(native, dir, "d.txt", linear).base_samples, 2);
    // Comments after the values, Windows line ends and blank lines, as numpy.loadtxt takes them.
    write_text(file, rows(11, ok) + "2e-05 0.055 # last\r\n\r\n  \n");
    EXPECT_EQ(with_design(native, dir, "d.txt", linear).base_samples, 2);
    write_text(file, rows(8, ok));  // N = 2 at k + 2 = 4 without second order
    EXPECT_EQ(with_design(native, dir, "d.txt",
                          R"([{"op": "remove", "path": "/parameters/0/log"}, {"op": "add", "path": "/second_order", "value": false}])")
                  .base_samples,
              2);
    auto fails = [&](const std::string& text, const std::vector<std::string>& fragments,
                     const std::string& patch = "") {
        write_text(file, text);
        expect_input_error([&] { with_design(native, dir, "d.txt", patch.empty() ? linear : patch); }, fragments);
    };
    fails(rows(8, ok), {"design: ", file, "8 rows: not N (2k + 2) = N 6"});
    fails(rows(11, ok) + "2e-05 0.07\n", {file + ":13: value 2: 0.07 is outside its bounds [0.05, 0.06]"});
    fails(rows(3, ok) + "2e-05 x\n", {file + ":5: value 2: 'x' is not a finite number"});
    fails(rows(3, ok) + "2e-05\n", {file + ":5: 1 values, expected 2"});
    fails(rows(3, ok) + "2e-05 0.055 1\n", {file + ":5: more than 2 values"});
    fails("# nothing\n", {file + ": no rows"});
    fails(rows(12, ok), {"a design file holds the values themselves; drop 'log'"}, "[]");
    fails(rows(12, ok), {"design: a design file serves the sobol and morris methods only"},
          R"([{"op": "remove", "path": "/parameters/0/log"}, {"op": "replace", "path": "/method", "value": "sweep"}])");
    expect_input_error([&] { parse_study(native.document.patch(nlohmann::json::parse(R"([{"op": "add", "path": "/design", "value": "d.txt"}, {"op": "remove", "path": "/parameters/0/log"}])")),
                                         (dir / "s.json").string()); },
                       {"base_samples: set by the rows of the design file"});
    expect_input_error([&] { with_design(native, dir, "no-such.txt", linear); }, {"design: ", "no-such.txt"});
    std::filesystem::remove_all(dir);
}

// A Morris design imports with its trajectories checked: a step moving two coordinates is refused,
// naming the file.
TEST(Sensitivity, AnImportedMorrisDesignMustBeTrajectories) {
    const auto dir = scratch("morris-design");
    nlohmann::json d = small_study("morris").document;
    d["parameters"][0].erase("log");
    d["trajectories"] = 3;
    const Study native = parse_study(d, "small-morris");
    const Eigen::MatrixXd design = study_design(native);
    const std::string file = (dir / "m.txt").string();
    write_design_file(file, names_of(native), design);
    const Study imported = with_design(native, dir, "m.txt");
    EXPECT_EQ(imported.trajectories, 3);
    EXPECT_EQ(study_design(imported), design);

    Eigen::MatrixXd broken = design;
    broken(1, 0) = broken(0, 0) == native.parameters[0].lower ? native.parameters[0].upper : native.parameters[0].lower;
    broken(1, 1) = broken(0, 1) == native.parameters[1].lower ? native.parameters[1].upper : native.parameters[1].lower;
    write_design_file(file, names_of(native), broken);
    expect_input_error([&] { with_design(native, dir, "m.txt"); }, {"design: ", file, "not a Morris design"});
    write_design_file(file, names_of(native), design.topRows(8));
    expect_input_error([&] { with_design(native, dir, "m.txt"); }, {file, "8 rows: not r (k + 1) = r 3"});
    std::filesystem::remove_all(dir);
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// The Ishigami function, a = 7, b = 0.1, of physical values on [-pi, pi]^3.
double ishigami(const Eigen::VectorXd& x) {
    const double s1 = std::sin(x[0]), s2 = std::sin(x[1]);
    return s1 + 7 * s2 * s2 + 0.1 * std::pow(x[2], 4) * s1;
}

// Published indices (Ishigami & Homma 1990; Sobol' & Levitan 1999).
constexpr double kIshigamiS1[3] = {0.3139, 0.4424, 0};
constexpr double kIshigamiST[3] = {0.5576, 0.4424, 0.2437};
constexpr double kIshigamiS13 = 0.2437;

// The indices from a design file of the Ishigami function's inputs, as a user of SALib would get
// them: read the rows, evaluate, analyse.
SobolIndices analyse_ishigami_file(const std::string& path, int n_base) {
    const Eigen::MatrixXd x =
        read_design_file(path, Eigen::VectorXd::Constant(3, -kPi), Eigen::VectorXd::Constant(3, kPi));
    EXPECT_EQ(x.rows(), saltelli_rows(3, n_base));
    Eigen::VectorXd y(x.rows());
    for (Eigen::Index r = 0; r < x.rows(); ++r) y[r] = ishigami(x.row(r).transpose());
    return sobol_indices(y, 3, static_cast<int>(x.rows() / 8), 200, 1);
}

// Within SALib's half-widths (a little more: the published values are rounded to 1e-4).
void expect_published_ishigami(const SobolIndices& s) {
    for (int i = 0; i < 3; ++i) {
        EXPECT_LE(std::abs(s.S1[i] - kIshigamiS1[i]), s.S1_conf[i] + 1e-4) << "S1 of x" << i + 1 << ": " << s.S1[i];
        EXPECT_LE(std::abs(s.ST[i] - kIshigamiST[i]), s.ST_conf[i] + 1e-4) << "ST of x" << i + 1 << ": " << s.ST[i];
        EXPECT_LT(s.S1_conf[i], 0.1);
        EXPECT_LT(s.ST_conf[i], 0.1);
        for (int l = i + 1; l < 3; ++l) {
            const double published = i == 0 && l == 2 ? kIshigamiS13 : 0;
            EXPECT_LE(std::abs(s.S2(i, l) - published), s.S2_conf(i, l) + 1e-4)
                << "S2 of x" << i + 1 << " x" << l + 1 << ": " << s.S2(i, l);
            EXPECT_LT(s.S2_conf(i, l), 0.15);
        }
    }
}

}  // namespace

// The round trip on Ishigami: ringjump's design exported in SALib's layout, evaluated elsewhere,
// read back and analysed, gives the published indices within the reported intervals.
TEST(Sensitivity, IshigamiRoundTripThroughADesignFile) {
    const auto dir = scratch("ishigami");
    const int N = 4096;
    const Eigen::MatrixXd unit = saltelli_design(3, N, 1);
    Eigen::MatrixXd x = (2 * kPi) * unit.array() - kPi;
    write_design_file((dir / "ishigami.txt").string(), {"x1", "x2", "x3"}, x);
    // Every value comes back bitwise.
    EXPECT_EQ(read_design_file((dir / "ishigami.txt").string(), Eigen::VectorXd::Constant(3, -kPi),
                               Eigen::VectorXd::Constant(3, kPi)),
              x);
    expect_published_ishigami(analyse_ishigami_file((dir / "ishigami.txt").string(), N));
    std::filesystem::remove_all(dir);
}

// A design made elsewhere: plain uniform A and B laid out as SALib's sampler lays them out
// (A, AB^(1..D), BA^(1..D), B for each base sample) and saved as numpy.savetxt saves them.
TEST(Sensitivity, IshigamiFromADesignMadeElsewhere) {
    const auto dir = scratch("ishigami-elsewhere");
    const int N = 8192, D = 3;
    std::mt19937_64 rng(20);
    auto uniform = [&rng] { return -kPi + 2 * kPi * (static_cast<double>(rng() >> 11) * 0x1p-53); };
    std::FILE* f = std::fopen((dir / "salib.txt").string().c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "# x1 x2 x3\n");
    auto row = [f](const double* v) { std::fprintf(f, "%.18e %.18e %.18e\n", v[0], v[1], v[2]); };
    for (int j = 0; j < N; ++j) {
        double A[D], B[D];
        for (double& a : A) a = uniform();
        for (double& b : B) b = uniform();
        row(A);
        for (int i = 0; i < D; ++i) {
            double AB[D] = {A[0], A[1], A[2]};
            AB[i] = B[i];
            row(AB);
        }
        for (int i = 0; i < D; ++i) {
            double BA[D] = {B[0], B[1], B[2]};
            BA[i] = A[i];
            row(BA);
        }
        row(B);
    }
    std::fclose(f);
    expect_published_ishigami(analyse_ishigami_file((dir / "salib.txt").string(), N));
    std::filesystem::remove_all(dir);
}

// "second_order" sets SALib's layout: without it, N (k + 2) rows, the same A and AB rows, and an
// analysis without S2; with it (the default), S2 and S2_conf as k x k nested arrays, null on and
// below the diagonal. Made-up heights stand in for runs.
TEST(Sensitivity, SecondOrderSetsTheLayoutAndTheAnalysis) {
    const Study with = small_study("sobol");
    nlohmann::json d = with.document;
    d["second_order"] = false;
    const Study without = parse_study(d, "first-order");
    const Eigen::MatrixXd full = study_design(with), first = study_design(without);
    ASSERT_EQ(full.rows(), 4 * 6);
    ASSERT_EQ(first.rows(), 4 * 4);
    for (int j = 0; j < 4; ++j) {
        EXPECT_EQ(first.middleRows(4 * j, 3), full.middleRows(6 * j, 3)) << j;  // A, AB^(1), AB^(2)
        EXPECT_EQ(first.row(4 * j + 3), full.row(6 * j + 5)) << j;            // B
    }
    auto rows_of = [](const Eigen::MatrixXd& design) {
        std::vector<StudyRow> rows;
        for (Eigen::Index r = 0; r < design.rows(); ++r) {
            StudyRow row{static_cast<long>(r), design.row(r).transpose(), {}};
            row.outputs.ok = true;
            row.outputs.apex_height_m = 0.3 + 1e3 * row.values(0) * row.values(1) + row.values(1);
            rows.push_back(row);
        }
        return rows;
    };
    const nlohmann::json a = analyse(with, rows_of(full)), b = analyse(without, rows_of(first));
    EXPECT_EQ(a["names"], nlohmann::json({"b_bend", "bumps[0].width"}));
    EXPECT_EQ(a["S1"], b["S1"]);
    EXPECT_EQ(a["ST_conf"].size(), 2u);
    EXPECT_FALSE(b.contains("S2"));
    ASSERT_TRUE(a.contains("S2") && a.contains("S2_conf"));
    for (const char* key : {"S2", "S2_conf"}) {
        ASSERT_EQ(a[key].size(), 2u) << key;
        EXPECT_TRUE(a[key][0][0].is_null() && a[key][1][0].is_null() && a[key][1][1].is_null()) << key;
        EXPECT_TRUE(a[key][0][1].is_number()) << key;
    }
}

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
