// Google Benchmark timings of the simulator's kernels: one step of each integrator at several
// particle counts, building a shape, and one whole evaluation. Ratios, not absolute times,
// are what to compare: build/ringjump_benchmarks --benchmark_format=console

#include <benchmark/benchmark.h>

#include <ringjump/sim/model/cyclic_band.hpp>
#include <ringjump/sim/step/explicit_integrator.hpp>
#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace {

using namespace ringjump;

Scene dish(int particles) {
    SceneRequest request;
    request.shape = "dish";
    request.level = 3;
    request.particles = particles;
    return make_scene(request, PhysicalConstants{});
}

// One step, in the middle of the contact phase (after 3 ms), for N particles.
template <class Stepper>
void step_kernel(benchmark::State& bench, double dt) {
    const Scene scene = dish(static_cast<int>(bench.range(0)));
    RingState state{scene.initial_position, Points::Zero(2, scene.model.particles), 0.0};
    Stepper stepper;
    stepper.start(scene.model, dt, state);
    while (state.time_s < 3e-3) stepper.step(scene.model, dt, state);
    const RingState start = state;
    long count = 0;
    for (auto _ : bench) {
        stepper.step(scene.model, dt, state);
        if (++count % 100 == 0) {  // stay in the contact phase
            bench.PauseTiming();
            state = start;
            stepper.start(scene.model, dt, state);
            bench.ResumeTiming();
        }
    }
    bench.SetItemsProcessed(bench.iterations());
}

void BM_StepImplicit(benchmark::State& bench) { step_kernel<Integrator>(bench, kDefaultTimeStep_s); }
void BM_StepExplicit(benchmark::State& bench) { step_kernel<ExplicitIntegrator>(bench, 7e-8); }
BENCHMARK(BM_StepImplicit)->Arg(32)->Arg(64)->Arg(128)->Arg(256);
BENCHMARK(BM_StepExplicit)->Arg(64);

// The velocity stage's band kernel alone: a cyclic band matrix of 2N = 128 unknowns and
// half-bandwidth 4 (diagonally dominant, as the stage's is not quite, but the work is the same).
CyclicBandSolver band_matrix(int n) {
    CyclicBandSolver solver;
    solver.resize(n, 4);
    for (int i = 0; i < n; ++i) {
        solver.set(i, i, 10.0 + 0.01 * i);
        for (int k = 1; k <= 4; ++k) solver.set(i, (i + k) % n, 1.0 / (k + 1) + 1e-3 * i);
    }
    return solver;
}
void BM_BandFactorize(benchmark::State& bench) {
    CyclicBandSolver solver = band_matrix(128);
    for (auto _ : bench) benchmark::DoNotOptimize(solver.factorize());
}
void BM_BandSolve(benchmark::State& bench) {
    CyclicBandSolver solver = band_matrix(128);
    solver.factorize();
    Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(128, -1.0, 1.0);
    for (auto _ : bench) {
        solver.solve(rhs);
        benchmark::DoNotOptimize(rhs.data());
    }
}
BENCHMARK(BM_BandFactorize);
BENCHMARK(BM_BandSolve);

// Building the dish at level 3 (closure and energy solve, validity, placement).
void BM_BuildShape(benchmark::State& bench) {
    const ShapeProblem problem = preset_problem("dish");
    const Model model = make_model(PhysicalConstants{}, 64);
    ShapeSpec spec = problem.spec;
    spec.stored_energy_J = level_energy(3);
    for (auto _ : bench) benchmark::DoNotOptimize(build_shape(model, spec));
}
BENCHMARK(BM_BuildShape)->Unit(benchmark::kMicrosecond);

// One whole evaluation of the dish at level 3 in the default settings.
void BM_SimulateDish(benchmark::State& bench) {
    const Scene scene = dish(64);
    for (auto _ : bench) benchmark::DoNotOptimize(simulate(scene, RunOptions{}));
}
BENCHMARK(BM_SimulateDish)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
