// The search over a ShapeObjective: a global stage (NLopt or CMA-ES) then a local polish
// (NLopt), repeated over seeded starts run in parallel with OpenMP, checkpointed so that an
// interrupted search resumes where it stopped.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/optim/search/objective.hpp>

namespace ringjump::optim {

// Names accepted for each stage ("none" skips the stage).
const std::vector<std::string>& global_algorithms();  // crs2, direct-l, isres, esch, cmaes
const std::vector<std::string>& local_algorithms();   // bobyqa, cobyla, sbplx, neldermead
// isres and cobyla take the validity constraints as NLopt inequality constraints; the others
// see the smooth penalty of Evaluation::score.
bool takes_constraints(const std::string& algorithm);

// Most evaluations per start and most starts a search may ask for (each start keeps every
// evaluation in memory and in the checkpoint).
inline constexpr long kMaxEvaluations = 10'000'000;
inline constexpr int kMaxStarts = 1024;

struct SearchSettings {
    std::string global = "cmaes";
    std::string local = "bobyqa";
    long evaluations = 3000;    // per start, both stages together
    double local_share = 0.2;   // of `evaluations`, for the polish
    int starts = 2;             // start 0 from the base shape, the others from random points
    std::uint64_t seed = 1;
    std::optional<double> time_limit_s;  // wall time of the whole search
    std::optional<double> target;        // a start stops once its best score reaches this
    int threads = 0;                     // 0: OpenMP's default
    bool progress = false;               // a progress bar on stderr
    std::string checkpoint_path;         // empty: no checkpoint
    // Identifies the problem and settings a checkpoint belongs to; resuming with another is an
    // InputError. The caller includes everything that changes the search's path.
    nlohmann::json fingerprint;
    // Testing: stop as an interrupt would after this many new evaluations (-1: never).
    long interrupt_after = -1;
};

// Checks names and numbers; InputError saying what is wrong.
void validate(const SearchSettings& settings);

// Set from a signal handler: every start stops at its next evaluation and the checkpoint is
// written.
std::atomic<bool>& stop_requested();

// One evaluation as the search saw it (what a checkpoint stores).
struct Record {
    Eigen::VectorXd x;
    double score = 0;
    Constraints constraints{};
    bool valid = false, unstable = false;
    bool explored = false;  // evaluated at the exploration step (ShapeObjective::explore_dt_s)
    double wall_s = 0;  // time the evaluation took (reporting only)
};

struct StartResult {
    int start = 0;
    std::uint64_t seed = 0;
    Eigen::VectorXd best_x;
    double best_score = 0;    // at the fine step once the polish has evaluated any point
    long evaluations = 0;
    std::string found_by;     // the stage that found the best point
    std::string stop_reason;  // of the last stage run
    std::vector<Record> records;  // every evaluation, in order
};

struct SearchResult {
    Eigen::VectorXd best_x;
    Evaluation best;           // the best point evaluated again, with its outcome
    int best_start = 0;
    std::vector<StartResult> starts;
    long evaluations = 0;      // over all starts
    long new_evaluations = 0;  // evaluated in this run (the rest came from the checkpoint)
    long invalid_evaluations = 0, unstable_evaluations = 0;
    double wall_time_s = 0;
    bool interrupted = false;  // stopped early; the checkpoint holds everything done
};

// Reads a checkpoint strictly (InputError naming the file and the record): of this search's
// fingerprint and number of starts, unchanged since written (its checksum), each record's x of
// `dimension` numbers, no start with more records than the budget. The records of each start.
std::vector<std::vector<Record>> read_checkpoint_file(const std::string& path,
                                                      const SearchSettings& settings, int dimension);

// The checksum a checkpoint stores over its "starts" array (as nlohmann's dump() writes it).
std::string checkpoint_checksum(const nlohmann::json& starts);

// Runs the search. A start's path depends only on the problem, the settings and its seed, so
// the answer is the same on any thread count and any number of MPI ranks (batch.hpp: with
// several, the starts run in turn and each CMA-ES generation is spread over the ranks; every
// rank reads the checkpoint, rank 0 alone writes it). Throws InputError for bad settings or a
// checkpoint of another problem.
SearchResult search(const ShapeObjective& objective, const SearchSettings& settings);

// The evaluation index at which a start's best first came within `fraction` (relative) of
// `value`, or -1 if never; and the summed evaluation time up to it.
struct Reached {
    long evaluations = -1;
    double time_s = 0;
};
Reached first_within(const StartResult& start, double value, double fraction);

}  // namespace ringjump::optim
