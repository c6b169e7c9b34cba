// Fuzz target: constants files (sim/io/constants_file.cpp read_constants_file), then what every
// command does with one: the constants applied, a few posterior draws, and the file written and
// read back.
#include <nlohmann/json.hpp>
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        const std::string path = ringjump::fuzz::input_file(d, n, "fit.json");
        const ringjump::ConstantsFile file = ringjump::read_constants_file(path);
        (void)ringjump::apply_constants(file);
        if (file.posterior && file.posterior->parameters.size() <= 32)
            (void)ringjump::optim::sample_posterior(file, 3, 1);
        const std::string text = ringjump::constants_file_json(file).dump();
        (void)ringjump::parse_constants_file(nlohmann::json::parse(text), "written back");
    });
}
