// Fuzz target: calibration data files (optim/calibration.cpp read_measurements).
#include <ringjump/calibration.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        const std::string path = ringjump::fuzz::input_file(d, n, "data.csv");
        (void)ringjump::optim::read_measurements(path);
    });
}
