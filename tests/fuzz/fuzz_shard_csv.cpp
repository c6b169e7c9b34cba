// Fuzz target: the shard files of a sharded study, as `ringjump merge` reads them
// (optim/sensitivity/sensitivity.cpp merge_rows), then the analysis merge runs on the rows it returns. The
// input is one or more files, split at the byte 0x1e (ASCII's record separator), so that the
// fuzzer also mixes the parts of a study.
#include <vector>

#include <ringjump/optim/sensitivity/sensitivity.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        using namespace ringjump::optim;
        constexpr std::size_t kMaxParts = 8;  // the last part keeps any further separators
        std::vector<std::string> paths;
        std::size_t begin = 0;
        for (std::size_t i = 0; i < n && paths.size() + 1 < kMaxParts; ++i) {
            if (d[i] != 0x1e) continue;
            paths.push_back(ringjump::fuzz::input_file(
                d + begin, i - begin, "shard-" + std::to_string(paths.size()) + ".csv"));
            begin = i + 1;
        }
        paths.push_back(ringjump::fuzz::input_file(
            d + begin, n - begin, "shard-" + std::to_string(paths.size()) + ".csv"));
        Study study;
        const std::vector<StudyRow> rows = merge_rows(paths, study);
        if (rows.size() > 100000) return;
        (void)analyse(study, rows);
    });
}
