// Optimisation problem files (problems/optimize-*.json): the shape family and its bounds, the
// energy, the objective, the validity rules, the algorithms, the budget and the seed.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include <ringjump/sim/model/model.hpp>

#include <ringjump/optim/search/objective.hpp>
#include <ringjump/optim/search/search.hpp>

namespace ringjump::optim {

struct OptimizeProblem {
    std::string name;  // embedded name or file path
    std::string description;
    std::optional<int> level;  // when the energy was given as the paper's level
    ShapeObjective objective;
    SearchSettings search;
    nlohmann::json document;  // as read, with any overrides applied
};

// Reads a problem document; `where` names the source in errors (InputError saying what and
// where). Keys:
//   objective  "height" | "conversion"
//   level 1|2|3 or stored_energy_J
//   particles, shape, validity  as in a shape problem (the shape is the start and holds the
//                               fixed numbers)
//   variables  [{"name": "cosines[1]", "lower": -1, "upper": 1}, or {"names": [...], ...}]
//   search     {global, local, evaluations, local_share, starts, seed, time_limit_s, target}
//   simulation {dt_s, max_time_s}
//   robust     {constants, samples, statistic: "mean" | "quantile", q, seed}: the best shape
//              under a fit's posterior (RobustGoal); "constants" (relative to the problem
//              file's folder) or else `constants_file` (the command's --constants) names the fit,
//              whose values are then the nominal model too
OptimizeProblem parse_optimize_problem(const nlohmann::json& document, const std::string& where,
                                       const PhysicalConstants& constants,
                                       const std::string& constants_file = "");
// A file path, or the name of an embedded problem (optimize-level3, ...).
nlohmann::json read_optimize_document(const std::string& name_or_path);

// What identifies the search's path in a checkpoint: the document without the keys that only
// cut a search short or spread it over threads.
nlohmann::json search_fingerprint(const nlohmann::json& document,
                                  const PhysicalConstants& constants);

// The dish preset at the objective's energy, particle count and step: the shape to beat.
Scene dish_scene(const ShapeObjective& objective);
// The best shape of a search as a shape file (`ringjump optimize --out`): its profile, validity
// settings and energy, which `simulate --shape` runs again, with the optimum's record (score,
// parameters, outcome, the dish's outcome, how it was found, the provenance).
nlohmann::ordered_json optimum_shape_file(const OptimizeProblem& problem, const SearchResult& result,
                                          const Outcome& dish);
// Every evaluation of a search, in CSV (`--trace`), written whole.
void write_trace(const std::string& path, const SearchResult& result);

}  // namespace ringjump::optim
