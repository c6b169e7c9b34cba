// Bad input of every kind the readers take: each is an InputError that names the file and the
// place (key path or line), never a crash, a silent default or a result made up; the limits;
// a checkpoint that does not replay is refused and left as it was.

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <ringjump/optim/calibrate/calibration.hpp>
#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/optim/search/search.hpp>
#include <ringjump/optim/sensitivity/sensitivity.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

#include "helpers.hpp"
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace ringjump {
namespace {

using nlohmann::json;

// A folder of its own for each test's files.
std::filesystem::path scratch(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("ringjump-robust-" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

std::string write(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
}

std::string read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
}

// Runs `f`, which must throw InputError with every fragment in its message.
template <class F>
void expect_input_error(F&& f, std::initializer_list<std::string> fragments) {
    try {
        f();
        ADD_FAILURE() << "no InputError; wanted " << *fragments.begin();
    } catch (const InputError& e) {
        for (const std::string& fragment : fragments)
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
                << "message: " << e.what() << "\nwanted: " << fragment;
    }
}

const char* kGentleShape = R"({"shape": {"basis": "bumps", "bumps": [{"at": 0.5, "width": 0.08, "height": -1}]}})";

ShapeProblem shape_from(const std::string& text) { return parse_shape_problem(parse_json_strict(text, "s.json"), "s.json"); }

TEST(StrictJson, RefusesDuplicateKeysTrailingBytesAndOverflow) {
    EXPECT_NO_THROW(shape_from(kGentleShape));
    expect_input_error([] { parse_json_strict(R"({"a": 1, "b": {"c": 2, "c": 3}})", "f.json"); },
                       {"f.json", "b.c", "duplicate key"});
    expect_input_error([] { parse_json_strict(R"({"a": [{"x": 1}, {"x": 1, "x": 2}]})", "f.json"); },
                       {"a[1].x", "duplicate key"});
    expect_input_error([] { parse_json_strict(R"({"a": 1} {"b": 2})", "f.json"); },
                       {"f.json", "not valid JSON", "expected end of input"});
    expect_input_error([] { parse_json_strict(R"({"a": 1e400})", "f.json"); },
                       {"f.json", "1e400"});
    expect_input_error([] { parse_json_strict("", "f.json"); }, {"f.json", "not valid JSON"});
}

// nlohmann's lexer ends its input at a NUL: what follows one (garbage, a second value) must be
// refused, by the parse itself and so by every reader of files.
TEST(StrictJson, RefusesANulByteAndWhatFollowsItInEveryReader) {
    const std::string nul("{\"a\": 1}\0garbage", 16);
    expect_input_error([&] { parse_json_strict(nul, "f.json"); }, {"f.json", "NUL byte", "line 1, column 9"});
    expect_input_error([] { parse_json_strict(std::string("{\"a\": 1}\0", 9), "f.json"); }, {"NUL byte"});
    const auto dir = scratch("nul");
    const std::string tail("\0junk", 5);
    expect_input_error([&] { read_ring_argument(write(dir / "ring.json", R"({"diameter_m": 0.1})" + tail)); },
                       {"ring.json", "NUL byte"});
    expect_input_error([&] { read_constants_file(write(dir / "fit.json", R"({"constants": {"b_bend": 3e-5}})" + tail)); },
                       {"fit.json", "NUL byte"});
    expect_input_error([&] { load_shape_problem(write(dir / "shape.json", kGentleShape + tail)); },
                       {"shape.json", "NUL byte"});
    expect_input_error([&] {
        optim::read_data_file(write(dir / "data.json", R"({"measurements": [{"shape": "dish", "level": 3, "height_mm": 100}]})" + tail));
    }, {"data.json", "NUL byte"});
}

// A ring's key at the top of a file beside (or without) its "ring" section is refused, saying
// where it belongs, in every file that has a ring section.
TEST(StrictJson, ARingKeyAtTheTopOfAFileSaysItBelongsInTheRing) {
    const auto dir = scratch("top-ring");
    const std::string ring_file = write(dir / "ring.json", R"({"ring": {"mass_kg": 0.005}, "diameter_m": 0.2})");
    expect_input_error([&] { read_ring_argument(ring_file); }, {"ring.json", "diameter_m", "belongs in the \"ring\""});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "ring": {}, "payloads": []})"); },
                       {"s.json", "payloads", "belongs in the \"ring\""});
    expect_input_error([] { parse_constants_file(json::parse(R"({"constants": {"b_bend": 3e-5}, "mass_kg": 0.005})"), "c.json"); },
                       {"c.json", "mass_kg", "belongs in the \"ring\""});
    expect_input_error([&] {
        optim::read_data_file(write(dir / "data.json", R"({"thickness_m": 1e-4, "measurements": [{"shape": "dish", "level": 3, "height_mm": 100}]})"));
    }, {"data.json", "thickness_m", "belongs in the \"ring\""});
}

TEST(StrictJson, ShapeFilesRefuseUnknownKeysWrongTypesAndOutOfRangeNumbers) {
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "validty": {}})"); },
                       {"s.json", "validty", "unknown key"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "validity": "strict"})"); },
                       {"validity", "expected an object"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "validity": {"self_gap": 1}})"); },
                       {"validity.self_gap", "unknown key"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0], "nodes": [1]}})"); },
                       {"shape.nodes", "unknown key"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "bumps", "bumps": [{"at": 1.5, "width": 0.05, "height": -1}]}})"); },
                       {"shape.bumps[0].at", "out of range"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "bumps", "bumps": [{"at": -0.1, "width": 0.05, "height": -1}]}})"); },
                       {"shape.bumps[0].at", "out of range"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "bumps", "bumps": [{"at": 0.5, "width": 0.05, "height": "-1"}]}})"); },
                       {"shape.bumps[0].height", "expected a number"});
    expect_input_error([] { shape_from(R"({"particles": 1e9, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}})"); },
                       {"particles", "out of range", "4096"});
    expect_input_error([] { shape_from(R"({"particles": -64, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}})"); },
                       {"particles", "out of range"});
    expect_input_error([] { shape_from(R"({"particles": 1e300, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}})"); },
                       {"particles", "whole number"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "nodes", "nodes": [1, 0, 1, 0], "flat_runs": [{"at": 0, "particles": 60}]}})"); },
                       {"shape.flat_runs", "fewer than 8"});
    expect_input_error([] { shape_from(R"({"stored_energy_J": 1e-29, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}})"); },
                       {"stored_energy_J", "out of range"});
    expect_input_error([] { shape_from(R"({"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "validity": {"rotate_to_rest": 1}})"); },
                       {"validity.rotate_to_rest", "true or false"});
}

TEST(StrictJson, ReadingAFolderOrAMissingFileSaysSo) {
    const auto dir = scratch("folder");
    expect_input_error([&] { load_shape_problem(dir.string()); }, {dir.string(), "folder"});
    expect_input_error([&] { load_shape_problem((dir / "none.json").string()); }, {"cannot open", "none.json"});
}

nlohmann::json optimize_document() {
    return json::parse(R"({"objective": "height", "level": 1, "particles": 32,
      "shape": {"basis": "fourier", "cosines": [-1, 0, 0], "sines": [0, 0, 0]},
      "variables": [{"names": ["cosines[1]", "cosines[2]"], "lower": -1, "upper": 1}],
      "search": {"global": "cmaes", "local": "bobyqa", "evaluations": 30, "starts": 2, "seed": 3},
      "simulation": {"dt_s": 2e-5}})");
}

void expect_problem_error(const std::string& patch, std::initializer_list<std::string> fragments) {
    const json document = optimize_document().patch(json::parse(patch));
    expect_input_error([&] { optim::parse_optimize_problem(document, "p.json", PhysicalConstants{}); }, fragments);
}

// Every reader reads through read_text_file: a device, a pipe or an oversized file named as an
// input (a typo, a fuzzer's "shape": "/dev/zero") is refused at once, not read until memory ends.
TEST(StrictJson, OnlyRegularFilesOfBoundedSizeAreRead) {
    const auto dir = scratch("special");
    expect_input_error([] { read_json_file("/dev/zero"); }, {"/dev/zero", "not a regular file"});
    expect_input_error([] { read_csv_file("/dev/zero", 10, "a limit"); }, {"not a regular file"});
    const std::string fifo = (dir / "pipe.json").string();
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    expect_input_error([&] { read_json_file(fifo); }, {"pipe.json", "not a regular file"});
    const std::string huge = write(dir / "huge.csv", "x,y\n");
    std::filesystem::resize_file(huge, static_cast<std::uintmax_t>(kMaxInputFileBytes) + 1);  // sparse
    expect_input_error([&] { read_csv_file(huge, 10, "a limit"); }, {"huge.csv", "above the limit of 64 MiB"});
    expect_input_error([&] { read_json_file((dir / "absent.json").string()); }, {"absent.json", "does not exist"});
    SceneRequest request;
    request.shape = "/dev/zero.json";  // not a file at all: a shape name that is not one
    EXPECT_THROW(make_scene(request, PhysicalConstants{}), InputError);
}

TEST(StrictJson, OptimisationProblemsRefuseWhatTheyWouldHaveIgnored) {
    EXPECT_NO_THROW(optim::parse_optimize_problem(optimize_document(), "p.json", PhysicalConstants{}));
    expect_problem_error(R"([{"op": "add", "path": "/serach", "value": {}}])", {"p.json", "serach", "unknown key"});
    expect_problem_error(R"([{"op": "replace", "path": "/search", "value": []}])", {"search", "expected an object"});
    expect_problem_error(R"([{"op": "replace", "path": "/search/starts", "value": 1e10}])", {"search.starts", "out of range"});
    expect_problem_error(R"([{"op": "replace", "path": "/search/evaluations", "value": -5}])", {"search.evaluations", "out of range"});
    expect_problem_error(R"([{"op": "replace", "path": "/level", "value": 9}])", {"level", "out of range"});
    expect_problem_error(R"([{"op": "add", "path": "/variables/0/step", "value": 1}])", {"variables[0].step", "unknown key"});
    expect_problem_error(R"([{"op": "replace", "path": "/simulation/dt_s", "value": 1e-12}])",
                         {"simulation.dt_s", "limit of 5e+07 steps"});
    expect_problem_error(R"([{"op": "add", "path": "/simulation/dt", "value": 1e-5}])", {"simulation.dt", "unknown key"});
    // An index beyond any integer type is a name that is not understood, not a library's throw.
    expect_problem_error(R"([{"op": "replace", "path": "/variables/0/names/0", "value": "cosines[99999999999999999999]"}])",
                         {"p.json", "variables", "expected cosines[i]"});
}

json study_document() {
    return json::parse(R"({"shape": "cup", "level": 1, "particles": 32, "dt_s": 2e-5,
      "method": "morris", "trajectories": 2, "levels": 4, "seed": 2,
      "parameters": [{"name": "b_bend", "lower": 1e-5, "upper": 4e-5, "log": true}]})");
}

void expect_study_error(const std::string& patch, std::initializer_list<std::string> fragments) {
    const json document = study_document().patch(json::parse(patch));
    expect_input_error([&] {
        const optim::Study s = optim::parse_study(document, "study-x.json");
        optim::validate_scene(s);
    }, fragments);
}

TEST(StrictJson, StudiesRefuseBadScenesBeforeAnyRun) {
    EXPECT_NO_THROW(optim::validate_scene(optim::parse_study(study_document(), "study-x.json")));
    expect_study_error(R"([{"op": "replace", "path": "/levels", "value": 1}])", {"study-x.json", "levels", "out of range"});
    expect_study_error(R"([{"op": "replace", "path": "/dt_s", "value": 0}])", {"dt_s", "out of range"});
    expect_study_error(R"([{"op": "replace", "path": "/particles", "value": 3}])", {"particles", "out of range"});
    expect_study_error(R"([{"op": "replace", "path": "/level", "value": 9}])", {"level", "out of range"});
    expect_study_error(R"([{"op": "replace", "path": "/seed", "value": -1}])", {"seed", "out of range"});
    expect_study_error(R"([{"op": "replace", "path": "/trajectories", "value": 1e10}])", {"trajectories", "out of range"});
    expect_study_error(R"([{"op": "add", "path": "/parameters/0/logarithmic", "value": true}])",
                       {"parameters[0].logarithmic", "unknown key"});
    expect_study_error(R"([{"op": "add", "path": "/parameters/-", "value": {"name": "particles", "lower": 2, "upper": 64}}])",
                       {"parameters[1]", "particles must stay"});
    // The scene itself: the cup at this energy cannot be built at N = 8 (its dent is too sharp
    // for so few particles, or it does not close), found before a single run.
    expect_study_error(R"([{"op": "remove", "path": "/level"}, {"op": "add", "path": "/stored_energy_J", "value": 5}])",
                       {"study-x", "scene"});
}

TEST(Csv, TakesAByteOrderMarkCrlfAndQuotedFields) {
    const std::vector<CsvRow> rows = parse_csv("\xEF\xBB\xBFx,y\r\n\"1.5\",\"a, \"\"b\"\"\"\r\n# note\r\n\r\n3,4", "f.csv", 10, "limit");
    ASSERT_EQ(rows.size(), 4u);
    EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"x", "y"}));
    EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"1.5", "a, \"b\""}));
    EXPECT_TRUE(rows[2].comment);
    EXPECT_EQ(rows[3].line, 5);
    EXPECT_EQ(rows[3].fields, (std::vector<std::string>{"3", "4"}));
    expect_input_error([] { parse_csv("x,y\n\"1,2\n", "f.csv", 10, "limit"); }, {"f.csv:2", "quoted field is not closed"});
    expect_input_error([] { parse_csv("x\n1\n2\n3\n", "f.csv", 2, "the test's limit"); }, {"f.csv:3", "more than 2 rows", "the test's limit"});
    EXPECT_FALSE(parse_finite_number("1e400"));
    EXPECT_FALSE(parse_finite_number("nan"));
    EXPECT_FALSE(parse_finite_number("inf"));
    EXPECT_FALSE(parse_finite_number("1.5abc"));
    EXPECT_FALSE(parse_finite_number(""));
    EXPECT_EQ(*parse_finite_number(" +2.5 "), 2.5);
}

// The circle as a CSV file of N particles, with a BOM and CRLF line ends.
std::string circle_csv(int n) {
    std::ostringstream out;
    out.precision(17);
    out << "\xEF\xBB\xBFx,y\r\n";
    const double r = 0.05;
    for (int j = 0; j < n; ++j)
        out << r * std::sin(2 * kPi * j / n) << ',' << r - r * std::cos(2 * kPi * j / n) << "\r\n";
    return out.str();
}

TEST(Csv, ShapeFilesAreReadAsSpreadsheetsWriteThemAndLimited) {
    const auto dir = scratch("shape-csv");
    const Points x = read_shape_csv(write(dir / "circle.csv", circle_csv(64)));
    EXPECT_EQ(x.cols(), 64);
    expect_input_error([&] { read_shape_csv(write(dir / "big.csv", "x,y\n0,1e400\n")); }, {"big.csv:2", "finite numbers"});
    expect_input_error([&] { read_shape_csv(write(dir / "nan.csv", "x,y\nnan,0\n")); }, {"nan.csv:2", "finite numbers"});
    expect_input_error([&] { read_shape_csv(write(dir / "many.csv", circle_csv(kMaxParticles + 1))); },
                       {"many.csv", "4096 particles"});
    expect_input_error([&] { read_shape_csv(dir.string()); }, {"folder"});
}

// The grid search gives exactly the minimum over every pair of the plain double loop.
TEST(SelfDistance, TheGridGivesTheQuadraticSearchsAnswer) {
    for (const std::string preset : {"cap", "cup", "peanut", "dish"}) {
        for (int n : {32, 64, 256}) {
            const Model model = testing::paper_model(n);
            ShapeSpec spec = preset_problem(preset).spec;
            spec.stored_energy_J = level_energy(3);
            const Points x = build_shape(model, spec).position;
            EXPECT_EQ(min_self_distance(x, 0.0), min_self_distance(x)) << preset << " " << n;
        }
    }
    // A ring pinched until it nearly touches: the near pair is across, far along the ring.
    Points pinched = ring_from_bending_angles(testing::paper_model(64), Eigen::VectorXd::Zero(64));
    pinched.row(0) *= 0.02;
    EXPECT_EQ(min_self_distance(pinched, 0.0), min_self_distance(pinched));
    EXPECT_LT(min_self_distance(pinched), 3e-3);
}

// Neighbours are skipped by arc length: a finely sampled circle is as clear of itself as a
// coarse one (its diameter), not "closer to itself" by a few edges; and the check is fast.
TEST(SelfDistance, AFineCircleIsClearOfItself) {
    const Model model = testing::paper_model(kMaxParticles);
    Points x(2, kMaxParticles);
    const double r = 0.05;
    for (int j = 0; j < kMaxParticles; ++j)
        x.col(j) << r * std::sin(2 * kPi * j / kMaxParticles), r - r * std::cos(2 * kPi * j / kMaxParticles);
    const auto t0 = std::chrono::steady_clock::now();
    const double clear = min_self_distance(x, self_neighbour_arc(kDefaultSelfGap_m));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GT(clear, kDefaultSelfGap_m);
    EXPECT_LT(seconds, 1.0);
    EXPECT_NO_THROW(prepare_traced_shape(model, x, "fine circle"));
}

TEST(Limits, ParticlesStepsEnergyAndThreadsAreBounded) {
    expect_input_error([] { make_model(PhysicalConstants{}, kMaxParticles + 1); }, {"particles", "limit of 4096"});
    const Model model = testing::paper_model(32);
    const Scene scene{model, oval_shape(model, 0.02)};
    RunOptions run;
    run.dt_s = 1e-12;
    expect_input_error([&] { simulate(scene, run); }, {"limit of 5e+07 steps"});
    SceneRequest request;
    request.energy_J = 1e-29;
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"1e-29", "below the least"});
    request.shape = "dish";
    expect_input_error([&] { make_scene(request, PhysicalConstants{}); }, {"1e-29", "below the least"});
    EXPECT_EQ(capped_threads(0), 0);
    EXPECT_EQ(capped_threads(1), 1);
    EXPECT_LE(capped_threads(100000), kMaxWorkerThreads);
    EXPECT_GE(capped_threads(100000), 1);
}

TEST(Calibration, DataFilesRefuseAbsurdSigmaAndTakeSpreadsheetFiles) {
    const auto dir = scratch("data");
    const auto good = optim::read_measurements(
        write(dir / "good.csv", "\xEF\xBB\xBF\"shape\",level,height_mm,sigma_mm\r\n\"dish\",3,1180,20\r\n"));
    ASSERT_EQ(good.size(), 1u);
    EXPECT_EQ(good[0].shape, "dish");
    EXPECT_DOUBLE_EQ(good[0].sigma_m, 0.02);
    expect_input_error([&] { optim::read_measurements(write(dir / "tiny.csv", "shape,level,height_mm,sigma_mm\ndish,3,1180,1e-300\n")); },
                       {"tiny.csv:2", "sigma"});
    expect_input_error([&] { optim::read_measurements(write(dir / "lvl.csv", "shape,level,height_mm\ndish,1e300,1180\n")); },
                       {"lvl.csv:2", "level"});
    expect_input_error([&] { optim::read_measurements(write(dir / "inf.csv", "shape,level,height_mm\ndish,3,1e400\n")); },
                       {"inf.csv:2", "height_mm", "not a number"});
    expect_input_error([&] { optim::read_measurements(write(dir / "two.csv", "shape,level,height_mm,height_mm\ndish,3,1,1\n")); },
                       {"two.csv:1", "twice"});
}

// A JSON measurement is read by the CSV's rules: a height or a sigma in two units is refused,
// never one of them kept.
TEST(Calibration, AJsonMeasurementInTwoUnitsIsRefused) {
    const auto dir = scratch("two-units");
    auto data = [&](const std::string& row) {
        return write(dir / "data.json", R"({"measurements": [)" + row + "]}");
    };
    expect_input_error([&] { optim::read_data_file(data(R"({"shape": "dish", "level": 3, "height_mm": 100, "height_m": 0.2})")); },
                       {"data.json", "measurements[0]", "both height_mm and height_m"});
    expect_input_error([&] { optim::read_data_file(data(R"({"shape": "dish", "level": 3, "height_mm": 100, "sigma_mm": 5, "sigma_m": 0.005})")); },
                       {"data.json", "measurements[0]", "both sigma_mm and sigma_m"});
    EXPECT_NO_THROW(optim::read_data_file(data(R"({"shape": "dish", "level": 3, "height_mm": 100, "sigma_mm": 5})")));
}

// k_bend and the ring's flexural rigidity are one constant (R_flex = k_bend x the paper's
// particle length): a constants file's k_bend beside a ring's rigidity that disagrees is refused,
// wherever the ring comes from; one that agrees, or a --k-bend flag over the file, is taken.
TEST(Constants, AFilesKBendAndARingsRigidityThatDisagreeAreRefused) {
    const auto dir = scratch("two-rigidities");
    const PhysicalConstants paper;
    const double paper_k_bend = constant_value(paper, "k_bend");
    const std::string fit = write(dir / "fit.json", R"({"constants": {"k_bend": )" + json(2 * paper_k_bend).dump() + "}}");
    RingDescription ring;
    ring.flexural_rigidity_Nm2 = paper.flexural_rigidity_Nm2;
    expect_input_error([&] { choose_constants(fit, {}, {}, ring); }, {"fit.json", "k_bend", "drop"});
    expect_input_error([&] { choose_constants(fit, {}, ring, {}); }, {"fit.json", "k_bend", "drop"});
    EXPECT_NO_THROW(choose_constants(fit, {{"k_bend", paper_k_bend}}, ring, {}));
    EXPECT_NO_THROW(choose_constants(fit));
    ring.flexural_rigidity_Nm2 = 2 * paper.flexural_rigidity_Nm2;
    EXPECT_DOUBLE_EQ(choose_constants(fit, {}, {}, ring).physical.flexural_rigidity_Nm2, ring.flexural_rigidity_Nm2.value());
    expect_input_error([] {
        parse_constants_file(json::parse(R"({"constants": {"k_bend": 0.01}, "ring": {"flexural_rigidity_Nm2": 6.95e-4}})"), "c.json");
    }, {"c.json", "k_bend", "drop"});
}

// An arc position is a fraction of the circumference in [0, 1): 1 is the same point as 0.
TEST(Ring, ArcPositionsOfOneAreRefused) {
    PhysicalConstants c;
    c.payloads = {{1.0, 0.002}};
    EXPECT_NE(c.validate().find("payloads[0].at"), std::string::npos);
    EXPECT_NE(c.validate().find("same point as 0"), std::string::npos);
    c.payloads = {{0.999, 0.002}};
    EXPECT_EQ(c.validate(), "");
    c.payloads.clear();
    c.segments = {{0.9, 1.0, 5, 1, 3}};
    EXPECT_NE(c.validate().find("segments[0].to"), std::string::npos);
    c.segments = {{1.0, 0.1, 5, 1, 3}};
    EXPECT_NE(c.validate().find("segments[0].from"), std::string::npos);
    c.segments = {{0.9, 0.0, 5, 1, 3}};
    EXPECT_EQ(c.validate(), "");
    expect_input_error([] { parse_ring(json::parse(R"({"payloads": [{"at": 1.0, "mass_kg": 0.002}]})"), "r.json"); },
                       {"r.json", "payloads[0].at"});
}

// A design's names line must name the study's parameters in order: a design of other
// parameters, or with its columns swapped, is refused; a free comment is not a names line.
TEST(Sensitivity, ADesignsNamesLineMustBeTheStudysParameters) {
    const auto dir = scratch("design-names");
    const Eigen::VectorXd lower = Eigen::VectorXd::Zero(2), upper = Eigen::VectorXd::Ones(2);
    const std::vector<std::string> names = {"b_bend", "k_ground"};
    expect_input_error([&] { optim::read_design_file(write(dir / "swapped.txt", "# k_ground b_bend\n0.1 0.2\n"), lower, upper, names); },
                       {"swapped.txt:1", "names line", "# b_bend k_ground"});
    expect_input_error([&] { optim::read_design_file(write(dir / "other.txt", "# x1 x2\n0.1 0.2\n"), lower, upper, names); },
                       {"other.txt:1", "names line"});
    EXPECT_NO_THROW(optim::read_design_file(write(dir / "same.txt", "# b_bend k_ground\n0.1 0.2\n"), lower, upper, names));
    EXPECT_NO_THROW(optim::read_design_file(write(dir / "free.txt", "# made by SALib's saltelli.sample\n0.1 0.2\n"), lower, upper, names));
}

// Under the floor of stored energy (kMinStoredEnergy_J) the conversion is no number: null in
// the outcome's JSON, on a traced circle and on the exact polygon alike.
TEST(Limits, AConversionUnderTheEnergyFloorIsNotReported) {
    Outcome o;
    o.stored_energy_J = 4e-7;
    o.conversion = 7731;
    o.conversion_paper = 7731;
    EXPECT_FALSE(conversion_reported(o));
    EXPECT_TRUE(outcome_json(o)["conversion"].is_null());
    EXPECT_TRUE(outcome_json(o)["conversion_paper"].is_null());
    o.stored_energy_J = kMinStoredEnergy_J;
    o.conversion = 0.25;
    EXPECT_EQ(outcome_json(o)["conversion"], 0.25);
}

// A checkpoint with one record moved (its checksum made to match) does not replay: the search
// refuses it and the file is left byte for byte as it was; so is one whose x has the wrong
// length, one cut or edited (checksum), and one with more records than the budget.
TEST(Checkpoint, ThatDoesNotReplayIsRefusedAndLeftAsItWas) {
    const auto dir = scratch("checkpoint");
    optim::OptimizeProblem p = optim::parse_optimize_problem(optimize_document(), "p.json", PhysicalConstants{});
    p.search.checkpoint_path = (dir / "ck.json").string();
    p.search.interrupt_after = 16;
    const optim::SearchResult first = optim::search(p.objective, p.search);
    ASSERT_TRUE(first.interrupted);
    p.search.interrupt_after = -1;
    const json saved = json::parse(read(p.search.checkpoint_path));
    ASSERT_GE(saved["starts"][0]["records"].size(), 4u);

    auto rewrite = [&](json document, bool fix_checksum) {
        if (fix_checksum) document["checksum"] = optim::checkpoint_checksum(document["starts"]);
        write(p.search.checkpoint_path, document.dump() + "\n");
        return read(p.search.checkpoint_path);
    };
    auto refused = [&](const std::string& before, std::initializer_list<std::string> fragments) {
        expect_input_error([&] { optim::search(p.objective, p.search); }, fragments);
        EXPECT_EQ(read(p.search.checkpoint_path), before);
    };

    json moved = saved;
    moved["starts"][0]["records"][2]["x"][0] = moved["starts"][0]["records"][2]["x"][0].get<double>() + 0.01;
    refused(rewrite(moved, true), {"ck.json", "evaluation", "does not replay"});

    json edited = saved;
    edited["starts"][0]["records"][1]["score"] = 1.0;
    refused(rewrite(edited, false), {"ck.json", "checksum"});

    json short_x = saved;
    short_x["starts"][0]["records"][1]["x"] = json::array({0.1});
    refused(rewrite(short_x, true), {"ck.json", "starts[0].records[1].x", "variables"});

    json too_many = saved;
    for (int k = 0; k < 40; ++k) too_many["starts"][0]["records"].push_back(saved["starts"][0]["records"][0]);
    refused(rewrite(too_many, true), {"ck.json", "starts[0].records", "more than the budget"});

    json unknown = saved;
    unknown["note"] = "hand-edited";
    refused(rewrite(unknown, true), {"ck.json", "note", "unknown key"});

    // The checkpoint as saved still resumes.
    rewrite(saved, false);
    EXPECT_NO_THROW(optim::search(p.objective, p.search));
}

// Shards whose rows were cut, moved to another part, edited or renamed are refused, naming the
// file and line; the parts as written merge.
TEST(Merge, ChecksEveryRowAgainstTheDesignItsPartAndTheHeader) {
    const auto dir = scratch("merge");
    const optim::Study study = optim::parse_study(study_document(), "study-x.json");
    const Eigen::MatrixXd design = optim::study_design(study);
    std::vector<optim::StudyRow> part1, part2;
    for (Eigen::Index r = 0; r < design.rows(); ++r) {
        optim::StudyRow row{static_cast<long>(r), design.row(r).transpose(), {}};
        row.outputs.ok = true;
        row.outputs.apex_height_m = 0.3 + 0.01 * static_cast<double>(r);
        (r % 2 == 0 ? part1 : part2).push_back(row);
    }
    const std::string a = (dir / "study-x.shard-1-of-2.csv").string(), b = (dir / "study-x.shard-2-of-2.csv").string();
    optim::write_rows(a, study, part1, 0, 2);
    optim::write_rows(b, study, part2, 1, 2);
    optim::Study merged;
    EXPECT_EQ(optim::merge_rows({a, b}, merged).size(), static_cast<std::size_t>(design.rows()));
    const std::string text = read(b);

    auto changed = [&](const std::string& from, const std::string& to) {
        std::string t = text;
        const auto at = t.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        if (at != std::string::npos) t.replace(at, from.size(), to);
        write(b, t);
    };
    auto refused = [&](std::initializer_list<std::string> fragments) {
        optim::Study s;
        expect_input_error([&] { optim::merge_rows({a, b}, s); }, fragments);
    };
    write(b, text.substr(0, text.size() - 5));  // a copy cut off mid-row
    refused({"shard-2-of-2.csv", "cut off"});
    const std::string last_row = text.substr(text.rfind('\n', text.size() - 2) + 1);
    changed(last_row, last_row.substr(0, 6) + "\n");  // a short row
    refused({"shard-2-of-2.csv:", "fields"});
    changed("\n1,", "\n0,");  // row 0 in part 2
    refused({"shard-2-of-2.csv:6", "part 2 of 2"});
    changed("\n1,", "\n99,");
    refused({"shard-2-of-2.csv:6", "not a row of the design"});
    char value[40];
    std::snprintf(value, sizeof value, ",%.17g,", design(1, 0));
    changed(value, ",0.5,");
    refused({"shard-2-of-2.csv:6", "b_bend", "not the design's value"});
    changed(",apex_height_m,", ",apex_m,");
    refused({"shard-2-of-2.csv:5", "apex_m", "expected 'apex_height_m'"});
    std::snprintf(value, sizeof value, ",1,%.17g,", 0.3 + 0.01 * 1.0);
    changed(value, ",1,nan,");
    refused({"shard-2-of-2.csv:6", "apex_height_m", "not a finite number"});
    changed("# rows: ", "# rows: x");
    refused({"shard-2-of-2.csv:3", "rows"});
    changed("# shard: 2/2", "# shard: 2/2abc");
    refused({"shard-2-of-2.csv:4", "I/N"});
    write(b, text);
    EXPECT_NO_THROW(optim::merge_rows({a, b}, merged));
}

TEST(Output, IsWrittenWholeAndCheckedBeforehand) {
    const auto dir = scratch("output");
    const std::string path = (dir / "sub" / "out.txt").string();
    write_file_atomically(path, "whole\n");
    EXPECT_EQ(read(path), "whole\n");
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
    EXPECT_THROW(prepare_output_file(dir.string(), "--out"), IoError);  // a folder
    write(dir / "file", "x");
    EXPECT_THROW(prepare_output_folder((dir / "file" / "inside").string(), "--results"), IoError);
    EXPECT_NO_THROW(prepare_output_file((dir / "new" / "trace.csv").string(), "--trace"));
}

// The IoError `f` must throw, its message.
template <class F>
std::string io_error(F&& f) {
    try {
        f();
    } catch (const IoError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no IoError";
    return "";
}

TEST(Output, ARegularFileIsReplacedWholeByANewFile) {
    const auto dir = scratch("output-regular");
    const std::string path = write(dir / "out.txt", "old\n");
    struct stat before{}, after{};
    ::stat(path.c_str(), &before);
    write(path + ".part", "a leftover");  // of a run that was stopped
    write_file_atomically(path, "new\n");
    ::stat(path.c_str(), &after);
    EXPECT_EQ(read(path), "new\n");
    EXPECT_NE(before.st_ino, after.st_ino);  // renamed over, never rewritten in place
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
}

TEST(Output, ASymlinkKeepsItsLinkAndItsTargetIsReplaced) {
    const auto dir = scratch("output-symlink");
    write(dir / "target.txt", "old\n");
    std::filesystem::create_symlink("target.txt", dir / "link.txt");
    EXPECT_NO_THROW(prepare_output_file((dir / "link.txt").string(), "--out"));
    write_file_atomically((dir / "link.txt").string(), "new\n");
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.txt"));
    EXPECT_EQ(read((dir / "target.txt").string()), "new\n");
    // A dangling link: its target is made, the link kept.
    std::filesystem::create_symlink("made.txt", dir / "dangling.txt");
    write_file_atomically((dir / "dangling.txt").string(), "made\n");
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "dangling.txt"));
    EXPECT_EQ(read((dir / "made.txt").string()), "made\n");
}

TEST(Output, ADeviceIsWrittenThroughAndAFullOneIsAnIoErrorWithTheReason) {
    const auto dir = scratch("output-device");
    // Through links, so that a writer that renames over them replaces the links, not the devices.
    std::filesystem::create_symlink("/dev/full", dir / "full");
    std::filesystem::create_symlink("/dev/null", dir / "null");
    const std::string full = (dir / "full").string(), null = (dir / "null").string();
    EXPECT_NO_THROW(prepare_output_file(full, "--out"));  // writable: full only when written
    const std::string message = io_error([&] { write_file_atomically(full, std::string(1 << 16, 'x')); });
    EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
    EXPECT_NE(message.find(full), std::string::npos) << message;
    EXPECT_NO_THROW(write_file_atomically(null, "discarded\n"));
    for (const std::string& link : {full, null}) {
        EXPECT_TRUE(std::filesystem::is_symlink(link)) << link;
        EXPECT_TRUE(std::filesystem::is_character_file(link)) << link;
    }
}

TEST(Output, AFifoIsWrittenThroughAndOneNobodyReadsIsAnIoErrorAtOnce) {
    const auto dir = scratch("output-fifo");
    const std::string fifo = (dir / "fifo").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_NO_THROW(prepare_output_file(fifo, "--out"));
    const std::string message = io_error([&] { write_file_atomically(fifo, "lost\n"); });
    EXPECT_NE(message.find("no process is reading"), std::string::npos) << message;
    const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    write_file_atomically(fifo, "through\n");
    char got[64] = {};
    EXPECT_EQ(::read(reader, got, sizeof got), 8);
    EXPECT_EQ(std::string(got), "through\n");
    ::close(reader);
    EXPECT_TRUE(std::filesystem::is_fifo(fifo));
}

TEST(Output, ASocketOrAFolderIsRefusedBeforeAndWhenWritten) {
    const auto dir = scratch("output-socket");
    const std::string socket_path = (dir / "socket").string();
    const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, socket_path.c_str(), sizeof address.sun_path - 1);
    ASSERT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
    EXPECT_NE(io_error([&] { prepare_output_file(socket_path, "--out"); }).find("socket"), std::string::npos);
    EXPECT_NE(io_error([&] { write_file_atomically(socket_path, "x"); }).find("socket"), std::string::npos);
    EXPECT_TRUE(std::filesystem::is_socket(socket_path));
    ::close(s);
    EXPECT_NE(io_error([&] { write_file_atomically(dir.string(), "x"); }).find("folder"), std::string::npos);
}

TEST(Output, AnOutputThatIsAnInputIsRefusedWhateverItsSpelling) {
    const auto dir = scratch("output-input");
    const std::string data = write(dir / "data.json", "{}");
    std::filesystem::create_hard_link(data, dir / "hard.json");
    std::filesystem::create_symlink("data.json", dir / "soft.json");
    for (const auto& same : {(dir / "." / "data.json").string(), (dir / "hard.json").string(),
                             (dir / "soft.json").string()})
        expect_input_error([&] { refuse_output_onto_inputs({"--save", same}, {{"--ring", "paper"}, {"--data", data}}); },
                           {"--save '" + same + "'", "--data '" + data + "'"});
    const std::string other = write(dir / "other.json", "{}");
    EXPECT_NO_THROW(refuse_output_onto_inputs({"--save", other}, {{"--data", data}}));
    EXPECT_NO_THROW(refuse_output_onto_inputs({"--save", (dir / "new.json").string()}, {{"--data", data}}));
    EXPECT_NO_THROW(refuse_output_onto_inputs({"--save", ""}, {{"--data", ""}}));
}

}  // namespace
}  // namespace ringjump
