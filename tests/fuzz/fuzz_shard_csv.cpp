// Fuzz target: the shard files of a sharded study, as `ringjump merge` reads them
// (optim/sensitivity.cpp merge_rows), then the analysis merge runs on the rows it returns.
#include "fuzz_target.hpp"
#include "sensitivity.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        using namespace ringjump::optim;
        const std::string path = ringjump::fuzz::input_file(d, n, "shard.csv");
        Study study;
        const std::vector<StudyRow> rows = merge_rows({path}, study);
        if (rows.size() > 100000) return;
        (void)analyse(study, rows);
    });
}
