// Fuzz target: optimisation problem files (optim/search/optimize_problem.cpp read_optimize_document,
// parse_optimize_problem), the checkpoint fingerprint and the search settings' check.
#include <ringjump/optim/search/optimize_problem.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        using namespace ringjump::optim;
        const std::string path = ringjump::fuzz::input_file(d, n, "optimize.json");
        const nlohmann::json document = read_optimize_document(path);
        const ringjump::PhysicalConstants constants;
        const OptimizeProblem problem = parse_optimize_problem(document, path, constants);
        (void)search_fingerprint(document, constants);
        validate(problem.search);
    });
}
