// Run under mpirun -np 2 by tests/mpi_test.sh: a batch's results reach every rank whole, and an
// item that throws on one rank gives every rank the same error naming it, not a hang.

#include <cstdio>
#include <stdexcept>
#include <string>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>

namespace batch = ringjump::batch;

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
    if (!ok) {
        ++failures;
        // Rank 0's words are seen; another rank's output is silenced, its exit code tells.
        std::printf("batch_check: FAIL (rank %d): %s\n", batch::rank(), what.c_str());
    }
}

}  // namespace

int main(int argc, char** argv) {
    const batch::Session mpi(argc, argv);
    check(batch::ranks() == 2, "expected 2 ranks, have " + std::to_string(batch::ranks()));

    // Every item's result on every rank, in item order, whoever computed it.
    const std::vector<double> squares = batch::run<double>(21, [](int i) { return i * i + 0.25; });
    for (int i = 0; i < 21; ++i) check(squares[static_cast<std::size_t>(i)] == i * i + 0.25, "item " + std::to_string(i));
    const std::vector<std::string> texts = batch::run<std::string>(5, [](int i) { return std::string(static_cast<std::size_t>(i), 'x'); });
    for (int i = 0; i < 5; ++i) check(texts[static_cast<std::size_t>(i)].size() == static_cast<std::size_t>(i), "text " + std::to_string(i));

    // Item 7 runs on rank 1 (7 % 2) and throws: every rank gets the InputError, named.
    try {
        (void)batch::run<double>(10, [](int i) {
            if (i == 7) throw ringjump::InputError("no such shape");
            return 1.0;
        });
        check(false, "a failing item gave no error");
    } catch (const ringjump::InputError& e) {
        check(std::string(e.what()) == "rank 1, item 7: no such shape", std::string("message: ") + e.what());
    }
    // Two failures: the lowest item's is the one every rank reports, of its own type.
    try {
        (void)batch::run<double>(10, [](int i) -> double {
            if (i == 4) throw std::runtime_error("a bug");
            if (i == 5) throw ringjump::UnstableError("blew up");
            return 1.0;
        });
        check(false, "failing items gave no error");
    } catch (const ringjump::InputError&) {
        check(false, "an internal error came back as an input error");
    } catch (const std::runtime_error& e) {
        check(std::string(e.what()) == "rank 0, item 4: a bug", std::string("message: ") + e.what());
    }
    // Still in step after the errors: a decision taken together.
    check(batch::largest(batch::rank()) == 1, "largest rank");
    if (batch::is_root() && failures == 0) std::printf("batch_check: ok on %d ranks\n", batch::ranks());
    return failures == 0 ? 0 : 1;
}
