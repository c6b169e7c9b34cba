// The batch of optim/parallel/batch.hpp on one rank (the library, Python, a program not started by
// mpirun): the plain OpenMP loop, results in item order, an item's exception as it was thrown;
// and the byte encoding that carries results between ranks, bitwise. Two ranks: tests/mpi_test.sh.

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>

namespace ringjump {
namespace {

TEST(Batch, OneRankWithoutASession) {
    EXPECT_EQ(batch::rank(), 0);
    EXPECT_EQ(batch::ranks(), 1);
    EXPECT_TRUE(batch::is_root());
    EXPECT_EQ(batch::share(17), 17);
    EXPECT_EQ(batch::largest(5), 5);
}

TEST(Batch, ResultsInItemOrderOnAnyThreadCount) {
    for (int threads : {1, 2, 3}) {
        omp_set_num_threads(threads);
        const std::vector<double> out = batch::run<double>(50, [](int i) { return std::sqrt(i + 0.5); });
        ASSERT_EQ(out.size(), 50U);
        for (int i = 0; i < 50; ++i) EXPECT_EQ(out[static_cast<std::size_t>(i)], std::sqrt(i + 0.5));
    }
    EXPECT_TRUE(batch::run<double>(0, [](int) { return 1.0; }).empty());
}

TEST(Batch, OneRankThrowsTheFirstFailingItemsErrorAsItWas) {
    try {
        (void)batch::run<double>(20, [](int i) -> double {
            if (i == 13) throw UnstableError("item thirteen");
            if (i == 6) throw InputError("item six");
            return 0;
        });
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "item six");  // no rank named: there is one
    }
}

TEST(Batch, EncodingIsBitwise) {
    const double values[] = {0.1, -0.0, std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::denorm_min()};
    batch::Writer w;
    for (const double x : values) batch::put(w, x);
    batch::put(w, std::optional<double>{});
    batch::put(w, std::optional<double>{2.5});
    batch::put(w, std::string("unstable: a, b\n"));
    batch::Reader r(w.bytes().data(), w.bytes().size());
    for (const double x : values) {
        double y = 1;
        batch::get(r, y);
        EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << x;
    }
    std::optional<double> none = 1.0, some;
    std::string text;
    batch::get(r, none);
    batch::get(r, some);
    batch::get(r, text);
    EXPECT_FALSE(none.has_value());
    EXPECT_EQ(some, 2.5);
    EXPECT_EQ(text, "unstable: a, b\n");
    EXPECT_TRUE(r.at_end());
    EXPECT_THROW((void)r.raw<double>(), std::logic_error);  // past the end: a mismatched encoding
}

}  // namespace
}  // namespace ringjump
