// Fuzz target: optimiser checkpoints (optim/search/search.cpp, read when search() resumes), for the
// small problem tests/fuzz/checkpoint-problem.json whose checkpoints make the seed corpus. A
// time limit far below one evaluation makes the search stop as soon as the checkpoint's records
// run out: the input is read and replayed, and only the final re-evaluation of the best point
// is simulated.
#include <ringjump/optim/search/optimize_problem.hpp>
#include <ringjump/optim/search/search.hpp>

#include "fuzz_target.hpp"

#ifndef RINGJUMP_FUZZ_CHECKPOINT_PROBLEM
#error "RINGJUMP_FUZZ_CHECKPOINT_PROBLEM: the problem file the checkpoints belong to"
#endif

namespace {

const ringjump::optim::OptimizeProblem& checkpoint_problem() {
    static const ringjump::optim::OptimizeProblem problem = [] {
        const std::string path = RINGJUMP_FUZZ_CHECKPOINT_PROBLEM;
        return ringjump::optim::parse_optimize_problem(
            ringjump::optim::read_optimize_document(path), path, ringjump::PhysicalConstants{});
    }();
    return problem;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const ringjump::optim::OptimizeProblem& problem = checkpoint_problem();
    return ringjump::fuzz::check_reader(data, size, [&](const std::uint8_t* d, std::size_t n) {
        ringjump::optim::SearchSettings settings = problem.search;
        settings.checkpoint_path = ringjump::fuzz::input_file(d, n, "checkpoint.json");
        settings.time_limit_s = 1e-9;  // not in the fingerprint
        settings.threads = 1;
        settings.progress = false;
        (void)ringjump::optim::search(problem.objective, settings);
    });
}
