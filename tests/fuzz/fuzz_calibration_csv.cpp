// Fuzz target: calibration data files (optim/calibrate/calibration.cpp read_data_file): a CSV file, or a
// JSON one (with its ring) when the input starts with '{'.
#include <ringjump/optim/calibrate/calibration.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        const bool json = n > 0 && d[0] == '{';
        const std::string path = ringjump::fuzz::input_file(d, n, json ? "data.json" : "data.csv");
        (void)ringjump::optim::read_data_file(path);  // its ring checked as it is read (parse_ring)
    });
}
