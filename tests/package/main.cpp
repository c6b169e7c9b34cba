// Uses the installed library: the dish at level 3 simulated, and one evaluation of the default
// optimisation problem's objective; prints both apex heights (m) and the version on one line.
#include <cstdio>

#include <ringjump/optim/search/objective.hpp>
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/model/version.hpp>

int main() {
    ringjump::SceneRequest request;
    request.shape = "dish";
    request.level = 3;
    const ringjump::Outcome dish =
        ringjump::simulate(ringjump::make_scene(request, ringjump::PhysicalConstants{}), ringjump::RunOptions{});
    const ringjump::optim::OptimizeProblem problem = ringjump::optim::parse_optimize_problem(
        ringjump::optim::read_optimize_document("optimize-level3"), "optimize-level3",
        ringjump::PhysicalConstants{});
    const ringjump::optim::Evaluation oval = ringjump::optim::evaluate(problem.objective, problem.objective.start());
    std::printf("%.17g %.17g %s\n", dish.apex_height_m, oval.score, ringjump::version());
    return dish.status == ringjump::RunStatus::ok && oval.valid ? 0 : 1;
}
