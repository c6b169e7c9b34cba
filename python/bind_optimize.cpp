// The module's optimize(): `ringjump optimize` on a problem, its options as keywords.
#include <optional>
#include <string>

#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/optim/search/search.hpp>
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/reports.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>

#include "bindings.hpp"
#include "convert.hpp"

namespace ringjump::python {

namespace {

const char* const optimize_doc = R"(Runs `ringjump optimize` on a problem: an embedded name (default optimize-level3), a problem
file, or the problem itself as a dict (what a problem file holds). Keywords, as the command
line's options: objective, algorithm, local, evals, starts, seed, threads, time_limit [s],
target, checkpoint (a path: saved as it goes, resumed from when it exists), out (the best shape
as a shape file, as --out), trace (every evaluation, CSV), constants (a constants file, as
--constants: the model, and the fit a "robust" problem draws from). Returns best_score, best_parameters,
shape (the profile), outcome, dish (the dish's outcome at the same energy), height_over_dish,
evaluations, new_evaluations, interrupted, wall_time_s.)";

// A problem name or file, or the problem as a dict (a problem file's content), and its name in
// messages.
struct ProblemDocument {
    std::string name;
    nlohmann::json document;
};

ProblemDocument read_problem(const py::object& problem_arg) {
    ProblemDocument p;
    if (py::isinstance<py::dict>(problem_arg)) {
        p.name = "problem (dict)";
        p.document = json_from_python(problem_arg, p.name);
    } else if (py::isinstance<py::str>(problem_arg)) {
        p.name = problem_arg.cast<std::string>();
        p.document = optim::read_optimize_document(p.name);
    } else {
        throw InputError("problem: expected a problem name, a file or a dict");
    }
    if (!p.document.is_object()) throw InputError(p.name + ": expected a JSON object");
    if (p.document.contains("search") && !p.document["search"].is_object())
        throw InputError(p.name + ": search: expected an object");
    return p;
}

// The keywords that are not the problem's own: the command line's options of a run.
struct RunKeywords {
    std::optional<double> time_limit, target;
    std::string checkpoint, out, trace, constants_file;
    int threads = 0;
};

// Puts the keywords of the problem into `document` and returns the others.
RunKeywords apply_keywords(nlohmann::json& document, const py::kwargs& overrides) {
    RunKeywords run;
    for (const auto& [k, v] : overrides) {
        const std::string key = py::str(k);
        const nlohmann::json value = json_from_python(v, "optimize(): " + key);
        auto number = [&] {
            if (!value.is_number()) throw InputError("optimize(): " + key + ": expected a number");
            return value.get<double>();
        };
        if (key == "objective") document["objective"] = value;
        else if (key == "algorithm") document["search"]["global"] = value;
        else if (key == "local") document["search"]["local"] = value;
        else if (key == "evals") document["search"]["evaluations"] = value;
        else if (key == "starts" || key == "seed") document["search"][key] = value;
        else if (key == "threads") run.threads = static_cast<int>(number());
        else if (key == "time_limit") run.time_limit = number();
        else if (key == "target") run.target = number();
        else if (key == "checkpoint" || key == "out" || key == "trace" || key == "constants") {
            if (!value.is_string()) throw InputError("optimize(): " + key + ": expected a path");
            std::string& path = key == "checkpoint" ? run.checkpoint
                                : key == "out"      ? run.out
                                : key == "trace"    ? run.trace
                                                    : run.constants_file;
            path = value.get<std::string>();
        } else
            throw InputError("optimize: unknown option '" + key + "' (objective, algorithm, local, "
                             "evals, starts, seed, threads, time_limit, target, checkpoint, out, trace, "
                             "constants)");
    }
    return run;
}

// What optimize() returns: the best shape, its outcome and the dish's, from the optimum's file.
py::dict optimum_dict(const optim::OptimizeProblem& problem, const optim::SearchResult& r,
                      const nlohmann::ordered_json& file) {
    py::dict d;
    py::dict parameters;
    for (int i = 0; i < problem.objective.dimension(); ++i)
        parameters[py::str(problem.objective.variables[i].name)] = r.best_x(i);
    d["best_score"] = r.best.score;
    d["best_parameters"] = parameters;
    d["shape"] = to_python(profile_to_json(problem.objective.spec_at(r.best_x).profile));
    d["outcome"] = to_python(outcome_json(r.best.outcome));
    d["dish"] = to_python(file["optimum"]["dish"]);
    d["height_over_dish"] = file["optimum"]["height_over_dish"].get<double>();
    d["evaluations"] = r.evaluations;
    d["new_evaluations"] = r.new_evaluations;
    d["interrupted"] = r.interrupted;
    d["wall_time_s"] = r.wall_time_s;
    if (file["optimum"].contains("robust")) d["robust"] = to_python(file["optimum"]["robust"]);
    return d;
}

py::dict optimize(const py::object& problem_arg, const py::kwargs& overrides) {
    ProblemDocument given = read_problem(problem_arg);
    const RunKeywords run = apply_keywords(given.document, overrides);
    const std::string& name = given.name;
    const PhysicalConstants constants =
        run.constants_file.empty() ? PhysicalConstants{} : apply_constants(read_constants_file(run.constants_file));
    optim::OptimizeProblem problem = optim::parse_optimize_problem(given.document, name, constants, run.constants_file);
    optim::SearchSettings& settings = problem.search;
    if (run.threads < 0) throw InputError("optimize(): threads: must be 0 (all cores) or more");
    settings.threads = capped_threads(run.threads);
    if (run.time_limit && !(*run.time_limit > 0)) throw InputError("optimize(): time_limit: must be positive");
    settings.time_limit_s = run.time_limit;
    settings.target = run.target;
    settings.checkpoint_path = run.checkpoint;
    optim::validate(settings);
    prepare_output_file(run.checkpoint, "checkpoint");
    prepare_output_file(run.out, "out");
    prepare_output_file(run.trace, "trace");
    optim::SearchResult r;
    Outcome dish;
    {
        py::gil_scoped_release release;
        r = optim::search(problem.objective, settings);
        if (r.best.valid) dish = simulate(optim::dish_scene(problem.objective), problem.objective.run);
    }
    if (!run.trace.empty()) optim::write_trace(run.trace, r);
    if (!r.best.valid)
        throw InputError(name + ": the search found no valid shape in " + std::to_string(r.evaluations) +
                         " evaluations: widen the variables' bounds or change the start");
    if (dish.status != RunStatus::ok) throw std::runtime_error("unstable: the dish: " + dish.message);
    const nlohmann::ordered_json file = optim::optimum_shape_file(problem, r, dish);
    if (!run.out.empty()) write_file_atomically(run.out, file.dump(2) + "\n");
    return optimum_dict(problem, r, file);
}

}  // namespace

void bind_optimize(py::module_& m) {
    m.def("optimize", &optimize, py::arg("problem") = "optimize-level3", optimize_doc);
}

}  // namespace ringjump::python
