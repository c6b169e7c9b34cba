// Fuzz target: sensitivity study files (optim/sensitivity/sensitivity.cpp load_study), then the study's
// design and base values when the design is of a size a study would run.
#include <ringjump/optim/sensitivity/sensitivity.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        using namespace ringjump::optim;
        const std::string path = ringjump::fuzz::input_file(d, n, "study.json");
        const Study study = load_study(path);
        // A design of at most some thousands of rows (a real one is a few hundred).
        const bool small = study.parameters.size() <= 16 && study.points <= 64 &&
                           study.trajectories <= 64 && study.levels <= 64 &&
                           study.base_samples <= 256 && study.relative_steps.size() <= 16;
        if (!small) return;
        (void)study_design(study);
        (void)base_values(study);
    });
}
