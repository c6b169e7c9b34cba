// The optimiser: the objective is the simulator's answer, invalid shapes never reach the
// simulator, searches are deterministic on any thread count and resume from a checkpoint to the
// same answer.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/optim/search/objective.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/optim/search/search.hpp>

namespace ringjump::optim {
namespace {

// A small, cheap problem (N = 32, level 1, dt = 2e-5 s: a few ms an evaluation) whose box holds
// both valid and invalid shapes.
nlohmann::json small_problem(double bound = 1.0) {
    return nlohmann::json::parse(R"({
      "objective": "height", "level": 1, "particles": 32,
      "shape": {"basis": "fourier", "cosines": [-1, 0, 0, 0], "sines": [0, 0, 0, 0]},
      "variables": [{"names": ["cosines[1]", "cosines[2]", "cosines[3]"], "lower": -1, "upper": 1}],
      "search": {"global": "cmaes", "local": "bobyqa", "evaluations": 60, "starts": 2, "seed": 7},
      "simulation": {"dt_s": 2e-5}
    })")
        .patch(nlohmann::json::parse(R"([{"op": "replace", "path": "/variables/0/lower", "value": )" +
                                     std::to_string(-bound) + R"(},
              {"op": "replace", "path": "/variables/0/upper", "value": )" + std::to_string(bound) + "}]"));
}

OptimizeProblem parse(const nlohmann::json& document) {
    return parse_optimize_problem(document, "test", PhysicalConstants{});
}

TEST(Objective, IsTheSimulatorsAnswerForTheSameShape) {
    const OptimizeProblem p = parse(small_problem());
    Eigen::VectorXd x(3);
    x << 0.2, 0.1, -0.05;
    const Evaluation e = evaluate(p.objective, x);
    ASSERT_TRUE(e.valid);
    const ShapeSpec spec = p.objective.spec_at(x);
    const Outcome direct =
        simulate({p.objective.model, make_shape(p.objective.model, spec, "test")}, p.objective.run);
    EXPECT_EQ(e.score, direct.apex_height_m);
    EXPECT_EQ(e.outcome.conversion, direct.conversion);

    OptimizeProblem c = p;
    c.objective.goal = Goal::conversion;
    EXPECT_EQ(evaluate(c.objective, x).score, direct.conversion);
}

// The farthest jump (issue 17): the score is how far the centre of gravity has gone sideways at
// the apex, whichever way (a mirrored shape scores the same); below the height asked a jump is
// infeasible, scored by its relative shortfall; the height is the distance objective's alone.
TEST(Objective, TheFarthestJumpAtAHeight) {
    nlohmann::json document = small_problem();
    document["objective"] = "distance";
    document["shape"]["sines"] = {0.3, 0.2, 0, 0};  // asymmetric: it jumps sideways
    const OptimizeProblem p = parse(document);
    Eigen::VectorXd x(3);
    x << 0.2, 0.1, -0.05;
    const Evaluation e = evaluate(p.objective, x);
    ASSERT_TRUE(e.valid);
    EXPECT_GT(std::abs(e.outcome.horizontal_displacement_m), 1e-3);
    EXPECT_EQ(e.score, std::abs(e.outcome.horizontal_displacement_m));
    // The mirror image: sines change sign, the same distance the other way.
    nlohmann::json mirrored = document;
    mirrored["shape"]["sines"] = {-0.3, -0.2, 0, 0};
    const Evaluation m = evaluate(parse(mirrored).objective, x);
    EXPECT_NEAR(m.outcome.horizontal_displacement_m, -e.outcome.horizontal_displacement_m, 1e-9);
    EXPECT_NEAR(m.score, e.score, 1e-9);
    // Held to twice its height: infeasible, by its shortfall of a half.
    OptimizeProblem high = p;
    high.objective.min_height_m = 2 * e.outcome.apex_height_m;
    const Evaluation h = evaluate(high.objective, x);
    EXPECT_FALSE(h.valid);
    EXPECT_NEAR(h.score, -0.5, 1e-12);
    // An invalid shape (here: a strip that yields at once) ranks below every valid one that
    // falls short, however short.
    OptimizeProblem brittle = high;
    brittle.objective.base.yield_strain = 1e-4;
    const Evaluation b = evaluate(brittle.objective, x);
    ASSERT_FALSE(b.valid);
    EXPECT_GT(b.constraints[1], 0.0);  // the strain constraint is what is violated
    EXPECT_LT(b.score, -1);
    OptimizeProblem low = p;
    low.objective.min_height_m = 0.5 * e.outcome.apex_height_m;
    EXPECT_EQ(evaluate(low.objective, x).score, e.score);
    nlohmann::json wrong = small_problem();
    wrong["min_height_m"] = 0.5;
    EXPECT_THROW(parse(wrong), InputError);  // a height for the height objective: meaningless
    document["min_height_m"] = -1;
    EXPECT_THROW(parse(document), InputError);
}

// Over random points of a box wide enough to hold many invalid shapes: an invalid shape is
// never simulated and scores below zero by its distance from validity; a valid one is simulated
// and scores its height.
TEST(Objective, InvalidShapesNeverReachTheSimulator) {
    // With a yield strain of 4e-3 instead of 6.8e-3, about half of this box bends too far.
    const OptimizeProblem p = parse(small_problem(3.0).patch(nlohmann::json::parse(R"([
        {"op": "add", "path": "/validity", "value": {"yield_strain": 0.004}}])")));
    std::mt19937_64 random(3);
    std::uniform_real_distribution<double> u(-3, 3);
    int valid = 0, invalid = 0;
    for (int k = 0; k < 60; ++k) {
        Eigen::VectorXd x(3);
        for (int i = 0; i < 3; ++i) x(i) = u(random);
        const ShapeValidity v = build_shape(p.objective.model, p.objective.spec_at(x)).validity;
        const Evaluation e = evaluate(p.objective, x);
        ASSERT_TRUE(std::isfinite(e.score));
        if (v.valid()) {
            ++valid;
            EXPECT_TRUE(e.valid);
            EXPECT_GT(e.outcome.steps, 0);
            EXPECT_GT(e.score, 0);
            for (double c : e.constraints) EXPECT_LE(c, 0);
        } else {
            ++invalid;
            EXPECT_FALSE(e.valid);
            EXPECT_EQ(e.outcome.steps, 0) << "an invalid shape was simulated";
            EXPECT_LT(e.score, 0);
            double violation = 0;
            for (double c : e.constraints) violation += std::max(c, 0.0);
            EXPECT_DOUBLE_EQ(e.score, -violation);
        }
    }
    EXPECT_GT(valid, 5);
    EXPECT_GT(invalid, 5);
}

TEST(Objective, ConstraintsGrowWithTheDistanceFromValidity) {
    ShapeValidity v;
    v.closed = true;
    v.self_clearance_m = -0.5e-3;
    v.max_strain = 0.008;
    v.strain_margin = -0.001;  // yield 0.007
    v.stand_offset_m = 2e-3;
    const Constraints c = validity_constraints(v);
    EXPECT_DOUBLE_EQ(c[0], 0.5);
    EXPECT_DOUBLE_EQ(c[1], 0.001 / 0.007);
    EXPECT_DOUBLE_EQ(c[2], 2.0);
    v.closed = false;
    v.closure_gap_m = 2e-3;
    for (double x : validity_constraints(v)) EXPECT_DOUBLE_EQ(x, 3.0);
}

void expect_same(const SearchResult& a, const SearchResult& b) {
    ASSERT_EQ(a.starts.size(), b.starts.size());
    EXPECT_EQ(a.best_x, b.best_x);
    EXPECT_EQ(a.best.score, b.best.score);
    EXPECT_EQ(a.evaluations, b.evaluations);
    for (std::size_t k = 0; k < a.starts.size(); ++k) {
        ASSERT_EQ(a.starts[k].records.size(), b.starts[k].records.size());
        for (std::size_t i = 0; i < a.starts[k].records.size(); ++i) {
            EXPECT_EQ(a.starts[k].records[i].x, b.starts[k].records[i].x);
            EXPECT_EQ(a.starts[k].records[i].score, b.starts[k].records[i].score);
        }
    }
}

// Each (global, local) pair on 1 and on 2 threads: the same path, bitwise; and the answer is a
// valid shape well above the start (the oval; the shapes the search finds jump far higher, so a
// search that lost its best point or never moved fails).
TEST(Search, SameSeedSameAnswerOnOneAndTwoThreads) {
    for (const auto& [global, local, starts] :
         std::vector<std::tuple<std::string, std::string, int>>{
             {"cmaes", "bobyqa", 2}, {"cmaes", "none", 1}, {"crs2", "sbplx", 2},
             {"isres", "cobyla", 2}}) {
        SCOPED_TRACE(global + " + " + local);
        OptimizeProblem p = parse(small_problem());
        p.search.global = global;
        p.search.local = local;
        p.search.starts = starts;
        p.search.threads = 1;
        const SearchResult one = search(p.objective, p.search);
        p.search.threads = 2;
        const SearchResult two = search(p.objective, p.search);
        expect_same(one, two);
        EXPECT_TRUE(one.best.valid);
        EXPECT_TRUE(build_shape(p.objective.model, p.objective.spec_at(one.best_x)).validity.valid());
        EXPECT_GT(one.best.score, 1.02 * evaluate(p.objective, p.objective.start()).score);
        EXPECT_LE(one.starts[0].evaluations, p.search.evaluations);
    }
}

// A coarse-step exploration: the global stage's evaluations are at the coarse step, the
// polish's at the fine one; the answer is a fine evaluation (the search's best is its fine
// score, not a coarse one), the same on 1 and 2 threads.
TEST(Search, ExploresAtTheCoarseStepAndPolishesAtTheFineOne) {
    OptimizeProblem p = parse(small_problem());
    p.objective.explore_dt_s = 8e-5;
    p.search.evaluations = 80;
    p.search.threads = 1;
    const SearchResult one = search(p.objective, p.search);
    p.search.threads = 2;
    expect_same(one, search(p.objective, p.search));
    const long local_budget = std::lround(p.search.local_share * p.search.evaluations);
    for (const StartResult& start : one.starts) {
        long coarse = 0;
        bool polishing = false;
        for (const Record& r : start.records) {
            // The global stage first, all coarse; then the polish, all fine.
            polishing |= !r.explored;
            EXPECT_EQ(r.explored, !polishing);
            coarse += r.explored;
            if (!r.explored) {
                EXPECT_LE(r.score, start.best_score);
            }
        }
        EXPECT_GE(coarse, p.search.evaluations - local_budget - 1);
        EXPECT_LT(coarse, start.evaluations);
        // The polish starts from the global stage's best point: BOBYQA's first 2n + 1 points
        // are that point (moved by at most its initial step, a twentieth of the range, where a
        // bound is near) and one step along each axis either way.
        const Record* best_coarse = nullptr;
        for (const Record& r : start.records)
            if (r.explored && (!best_coarse || r.score > best_coarse->score)) best_coarse = &r;
        ASSERT_NE(best_coarse, nullptr);
        const double step = 0.05 * 2.0;  // the range is [-1, 1]
        int checked = 0;
        for (const Record& r : start.records) {
            if (r.explored || checked == 2 * 3 + 1) continue;
            ++checked;
            EXPECT_LE((r.x - best_coarse->x).lpNorm<Eigen::Infinity>(), 2 * step + 1e-12)
                << "start " << start.start << ", polish point " << checked;
        }
    }
    // The best is what the fine step gives at the best point, re-simulated.
    ShapeObjective fine = p.objective;
    fine.explore_dt_s.reset();
    EXPECT_EQ(one.best.score, evaluate(fine, one.best_x).score);
    EXPECT_EQ(one.best.score, one.starts[one.best_start].best_score);
    // A coarse evaluation of the same point differs: the coarse step's error is systematic.
    EXPECT_NE(evaluate(p.objective.exploring(), one.best_x).score, one.best.score);
}

TEST(Search, EveryAlgorithmRunsWithinItsBudget) {
    std::vector<std::pair<std::string, std::string>> pairs;
    for (const std::string& g : global_algorithms()) pairs.push_back({g, "none"});
    for (const std::string& l : local_algorithms()) pairs.push_back({"none", l});
    for (const auto& [global, local] : pairs) {
        SCOPED_TRACE(global + " + " + local);
        OptimizeProblem p = parse(small_problem());
        p.search.global = global;
        p.search.local = local;
        p.search.starts = 1;
        p.search.evaluations = 40;
        const SearchResult r = search(p.objective, p.search);
        EXPECT_TRUE(r.best.valid);
        EXPECT_LE(r.evaluations, 40);
        EXPECT_GT(r.evaluations, 0);
        EXPECT_EQ(r.best.score, r.starts[0].best_score);
    }
}

TEST(Search, StopsAtTheTarget) {
    OptimizeProblem p = parse(small_problem());
    const double start_score = evaluate(p.objective, p.objective.start()).score;
    p.search.target = start_score;  // the first evaluation reaches it
    p.search.starts = 1;
    p.search.global = "crs2";
    const SearchResult r = search(p.objective, p.search);
    EXPECT_GE(r.best.score, start_score);
    EXPECT_LT(r.evaluations, p.search.evaluations);
}

// The wall-time stop ends a search with a huge budget, with its best so far.
TEST(Search, StopsAtTheTimeLimit) {
    OptimizeProblem p = parse(small_problem());
    p.search.evaluations = 1000000;
    p.search.time_limit_s = 0.5;
    const SearchResult r = search(p.objective, p.search);
    EXPECT_FALSE(r.interrupted);
    EXPECT_LT(r.evaluations, 5000);  // some hundreds in half a second
    EXPECT_GT(r.evaluations, 0);
    EXPECT_TRUE(r.best.valid);
    for (const StartResult& s : r.starts) EXPECT_EQ(s.stop_reason, "time limit");
}

// Interrupted after some evaluations and resumed from its checkpoint, a search ends where the
// uninterrupted one does, having simulated only what the checkpoint lacked.
TEST(Search, ResumesFromItsCheckpointToTheSameAnswer) {
    for (const std::string global : {"cmaes", "crs2"}) {
        SCOPED_TRACE(global);
        OptimizeProblem p = parse(small_problem());
        p.search.global = global;
        const SearchResult whole = search(p.objective, p.search);

        const std::string path =
            (std::filesystem::temp_directory_path() / ("ringjump-test-checkpoint-" + global + ".json")).string();
        std::filesystem::remove(path);
        p.search.checkpoint_path = path;
        p.search.interrupt_after = 45;
        const SearchResult first = search(p.objective, p.search);
        EXPECT_TRUE(first.interrupted);
        EXPECT_LT(first.evaluations, whole.evaluations);
        ASSERT_TRUE(std::filesystem::exists(path));

        p.search.interrupt_after = -1;
        const SearchResult resumed = search(p.objective, p.search);
        EXPECT_FALSE(resumed.interrupted);
        expect_same(whole, resumed);
        EXPECT_EQ(resumed.new_evaluations, whole.evaluations - first.evaluations);

        // A checkpoint of other settings is refused, not silently mixed in.
        p.search.seed = 8;
        p.search.fingerprint["search"]["seed"] = 8;
        EXPECT_THROW(search(p.objective, p.search), InputError);
        std::filesystem::remove(path);
    }
}

// Every input that changes a score is in the fingerprint: a checkpoint made on one ring is
// refused on another, naming what differs.
TEST(Search, CheckpointOfAnotherRingIsRefusedNamingWhatDiffers) {
    const nlohmann::json document = small_problem();
    const OptimizeProblem paper = parse(document);
    const std::string path =
        (std::filesystem::temp_directory_path() / "ringjump-test-checkpoint-ring.json").string();
    std::filesystem::remove(path);
    SearchSettings settings = paper.search;
    settings.checkpoint_path = path;
    settings.interrupt_after = 12;
    ASSERT_TRUE(search(paper.objective, settings).interrupted);
    settings.interrupt_after = -1;

    using Change = std::pair<std::string, void (*)(PhysicalConstants&)>;
    for (const auto& [what, change] : std::vector<Change>{
             {"payloads", [](PhysicalConstants& c) { c.payloads = {{0.5, 0.002}}; }},
             {"segments", [](PhysicalConstants& c) { c.segments = {{0.2, 0.3, 5, 1, 3}}; }},
             {"thickness_m", [](PhysicalConstants& c) { c.strip_thickness_m *= 2; }},
             {"yield_strain", [](PhysicalConstants& c) { c.yield_strain *= 2; }},
             {"diameter_m", [](PhysicalConstants& c) { c.diameter_m *= 1.5; }},
             {"mass_kg", [](PhysicalConstants& c) { c.mass_kg *= 1.5; }},
             {"flexural_rigidity_Nm2", [](PhysicalConstants& c) { c.flexural_rigidity_Nm2 *= 2; }},
             {"b_bend", [](PhysicalConstants& c) { c.bend_damping_Nm2s *= 2; }},
             {"mu_static", [](PhysicalConstants& c) { c.mu_static = 0.6; }},
             {"gravity_m_per_s2", [](PhysicalConstants& c) { c.gravity_m_per_s2 = 1.62; }}}) {
        SCOPED_TRACE(what);
        PhysicalConstants constants;
        change(constants);
        const OptimizeProblem other = parse_optimize_problem(document, "test", constants);
        SearchSettings resumed = other.search;
        resumed.checkpoint_path = path;
        try {
            search(other.objective, resumed);
            ADD_FAILURE() << "a checkpoint of the paper's ring resumed with another " << what;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("constants." + what), std::string::npos) << e.what();
        }
    }
    std::filesystem::remove(path);
}

// A replayed record must be the point the search asks for, not only of its dimension: a
// checkpoint whose records were swapped (its checksum made to match) is refused, both where
// NLopt asks one point at a time (crs2) and where a CMA-ES generation is asked at once.
TEST(Search, ReplayRefusesARecordAtAnotherPointOfTheSameDimension) {
    for (const std::string global : {"cmaes", "crs2"}) {
        SCOPED_TRACE(global);
        OptimizeProblem p = parse(small_problem());
        p.search.global = global;
        const std::string path =
            (std::filesystem::temp_directory_path() / ("ringjump-test-swapped-" + global + ".json")).string();
        std::filesystem::remove(path);
        p.search.checkpoint_path = path;
        p.search.interrupt_after = 45;
        ASSERT_TRUE(search(p.objective, p.search).interrupted);
        nlohmann::json checkpoint = nlohmann::json::parse(std::ifstream(path));
        nlohmann::json& records = checkpoint["starts"][0]["records"];
        ASSERT_GT(records.size(), 5u);
        ASSERT_NE(records[3]["x"], records[4]["x"]);
        std::swap(records[3]["x"], records[4]["x"]);
        checkpoint["checksum"] = checkpoint_checksum(checkpoint["starts"]);
        std::ofstream(path) << checkpoint.dump() << "\n";
        p.search.interrupt_after = -1;
        try {
            search(p.objective, p.search);
            ADD_FAILURE() << "a swapped record was replayed";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("another point"), std::string::npos) << e.what();
        }
        std::filesystem::remove(path);
    }
}

void expect_input_error(const nlohmann::json& document, const std::string& fragment) {
    try {
        parse(document);
        ADD_FAILURE() << "no error for " << fragment;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
}

TEST(OptimizeProblem, BadProblemsSayWhatAndWhere) {
    auto with = [](const std::string& patch) {
        return small_problem().patch(nlohmann::json::parse(patch));
    };
    expect_input_error(with(R"([{"op": "replace", "path": "/variables/0/names/0", "value": "cosines[9]"}])"),
                       "cosines[9]");
    expect_input_error(with(R"([{"op": "replace", "path": "/variables/0/names/0", "value": "nodes[0]"}])"),
                       "does not belong");
    expect_input_error(with(R"([{"op": "replace", "path": "/variables/0/lower", "value": 2}])"),
                       "lower must be below upper");
    expect_input_error(with(R"([{"op": "replace", "path": "/variables/0/upper", "value": -0.5}])"),
                       "variables");
    expect_input_error(with(R"([{"op": "replace", "path": "/search/global", "value": "magic"}])"),
                       "unknown global algorithm 'magic'");
    expect_input_error(with(R"([{"op": "replace", "path": "/objective", "value": "speed"}])"),
                       "unknown objective");
    expect_input_error(with(R"([{"op": "add", "path": "/stored_energy_J", "value": 0.05}])"),
                       "a level or a stored_energy_J");
    expect_input_error(with(R"([{"op": "replace", "path": "/level", "value": 4}])"), "level");
    expect_input_error(with(R"([{"op": "add", "path": "/search/budget", "value": 4}])"),
                       "search.budget: unknown key");
    expect_input_error(with(R"([{"op": "remove", "path": "/variables"}])"), "missing key 'variables'");
}

TEST(OptimizeProblem, EmbeddedProblemsParse) {
    for (const std::string name : {"optimize-level1", "optimize-level2", "optimize-level3"}) {
        SCOPED_TRACE(name);
        const OptimizeProblem p = parse(read_optimize_document(name));
        EXPECT_GT(p.objective.dimension(), 0);
        EXPECT_TRUE(evaluate(p.objective, p.objective.start()).valid);
    }
}

}  // namespace
}  // namespace ringjump::optim
