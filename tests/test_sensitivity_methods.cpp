#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <ringjump/optim/sensitivity/sensitivity_methods.hpp>

using Eigen::MatrixXd;
using Eigen::VectorXd;
using ringjump::optim::morris_delta;
using ringjump::optim::morris_design;
using ringjump::optim::morris_indices;
using ringjump::optim::MorrisIndices;
using ringjump::optim::saltelli_design;
using ringjump::optim::saltelli_rows;
using ringjump::optim::sobol_indices;
using ringjump::optim::SobolIndices;
using ringjump::optim::to_range;

namespace {

constexpr double kPi = std::numbers::pi;

// Evaluates f at rows [begin, end) of a design, as one shard of a study would.
VectorXd evaluate(const MatrixXd& design, const std::function<double(const VectorXd&)>& f,
                  Eigen::Index begin = 0, Eigen::Index end = -1) {
    if (end < 0) end = design.rows();
    VectorXd y(end - begin);
    for (Eigen::Index r = begin; r < end; ++r) y[r - begin] = f(design.row(r).transpose());
    return y;
}

// Ishigami on [-pi, pi]^3, taking unit coordinates.
double ishigami(const VectorXd& u) {
    constexpr double a = 7, b = 0.1;
    const VectorXd x = to_range(u, VectorXd::Constant(3, -kPi), VectorXd::Constant(3, kPi));
    const double s1 = std::sin(x[0]), s2 = std::sin(x[1]);
    return s1 + a * s2 * s2 + b * std::pow(x[2], 4) * s1;
}

// Bitwise equality, NaN included.
bool identical(const MatrixXd& a, const MatrixXd& b) {
    if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
    for (Eigen::Index i = 0; i < a.size(); ++i) {
        const auto x = std::bit_cast<std::uint64_t>(a.data()[i]);
        if (x != std::bit_cast<std::uint64_t>(b.data()[i])) return false;
    }
    return true;
}

bool identical(const SobolIndices& a, const SobolIndices& b) {
    return identical(a.S1, b.S1) && identical(a.S1_low, b.S1_low) &&
           identical(a.S1_high, b.S1_high) && identical(a.ST, b.ST) &&
           identical(a.ST_low, b.ST_low) && identical(a.ST_high, b.ST_high) &&
           identical(a.S1_conf, b.S1_conf) && identical(a.ST_conf, b.ST_conf) &&
           identical(a.S2, b.S2) && identical(a.S2_conf, b.S2_conf) &&
           identical(a.S2_low, b.S2_low) && identical(a.S2_high, b.S2_high) &&
           a.variance == b.variance && a.mean == b.mean && a.bootstrap_used == b.bootstrap_used;
}

}  // namespace

// ---- to_range ---------------------------------------------------------------------------------

TEST(SensitivityMethods, ToRangeMapsLinearlyAndGeometrically) {
    const VectorXd lower = (VectorXd(3) << -2, 1e-3, 5).finished();
    const VectorXd upper = (VectorXd(3) << 6, 1e1, 5).finished();
    const std::vector<bool> log_scale = {false, true, false};

    const VectorXd mid = to_range(VectorXd::Constant(3, 0.5), lower, upper, log_scale);
    EXPECT_DOUBLE_EQ(mid[0], 2);
    EXPECT_DOUBLE_EQ(mid[1], 0.1);  // the geometric mean of 1e-3 and 10
    EXPECT_EQ(mid[2], 5);           // a fixed parameter (lower == upper)

    const VectorXd quarter = to_range(VectorXd::Constant(3, 0.25), lower, upper, log_scale);
    EXPECT_DOUBLE_EQ(quarter[0], 0);
    EXPECT_NEAR(quarter[1], 1e-2, 1e-15);  // a quarter of the four decades

    // The bounds exactly, bitwise.
    EXPECT_EQ(to_range(VectorXd::Zero(3), lower, upper, log_scale), lower);
    EXPECT_EQ(to_range(VectorXd::Ones(3), lower, upper, log_scale), upper);

    // No flags: all linear.
    const VectorXd linear = to_range(VectorXd::Constant(3, 0.5), lower, upper);
    EXPECT_DOUBLE_EQ(linear[1], (1e-3 + 1e1) / 2);
}

TEST(SensitivityMethods, ToRangeRejectsBadInput) {
    const VectorXd u = VectorXd::Constant(2, 0.5);
    const VectorXd lower = VectorXd::Constant(2, 1), upper = VectorXd::Constant(2, 2);
    EXPECT_THROW(to_range(u, VectorXd::Constant(2, 0), upper, {true, false}),
                 std::invalid_argument);  // log with lower = 0
    EXPECT_THROW(to_range(u, VectorXd::Constant(2, -1), upper, {false, true}),
                 std::invalid_argument);  // log with lower < 0
    EXPECT_THROW(to_range(u, lower, upper, {true}), std::invalid_argument);  // flags' size
    EXPECT_THROW(to_range(VectorXd::Constant(3, 0.5), lower, upper), std::invalid_argument);
    EXPECT_THROW(to_range(u, VectorXd::Constant(3, 1), upper), std::invalid_argument);
    EXPECT_THROW(to_range(u, upper, lower), std::invalid_argument);  // lower above upper
    EXPECT_THROW(to_range(VectorXd::Constant(2, 1.5), lower, upper), std::invalid_argument);
    EXPECT_THROW(to_range(VectorXd::Constant(2, -0.1), lower, upper), std::invalid_argument);
    EXPECT_THROW(to_range(VectorXd::Constant(2, std::nan("")), lower, upper),
                 std::invalid_argument);
    EXPECT_THROW(to_range(u, lower, VectorXd::Constant(2, INFINITY)), std::invalid_argument);
}

// ---- Saltelli design and Sobol indices --------------------------------------------------------

// The base samples A and B of a Saltelli design in SALib's layout: the first and last row of
// each block of 2k + 2 (or k + 2) rows.
struct BaseSamples {
    MatrixXd A, B;
};
BaseSamples base_samples(const MatrixXd& design, int k, int N, bool second_order = true) {
    const int block = second_order ? 2 * k + 2 : k + 2;
    BaseSamples s{MatrixXd(N, k), MatrixXd(N, k)};
    for (int j = 0; j < N; ++j) {
        s.A.row(j) = design.row(j * block);
        s.B.row(j) = design.row(j * block + block - 1);
    }
    return s;
}

TEST(SensitivityMethods, SaltelliDesignHasSALibsBlocks) {
    const int k = 4, N = 64;
    for (const bool second_order : {true, false}) {
        SCOPED_TRACE(second_order ? "second order" : "first order only");
        const int block = second_order ? 2 * k + 2 : k + 2;
        const MatrixXd d = saltelli_design(k, N, 3, second_order);
        ASSERT_EQ(d.rows(), N * block);
        ASSERT_EQ(d.rows(), saltelli_rows(k, N, second_order));
        ASSERT_EQ(d.cols(), k);
        EXPECT_GE(d.minCoeff(), 0);
        EXPECT_LT(d.maxCoeff(), 1);

        const BaseSamples s = base_samples(d, k, N, second_order);
        EXPECT_FALSE(identical(s.A, s.B));
        for (int j = 0; j < N; ++j) {
            const MatrixXd A = s.A.row(j), B = s.B.row(j);
            for (int i = 0; i < k; ++i) {
                // AB^(i): A with column i from B; BA^(i): B with column i from A.
                MatrixXd AB = A, BA = B;
                AB(0, i) = B(0, i);
                BA(0, i) = A(0, i);
                ASSERT_TRUE(identical(d.row(j * block + 1 + i), AB)) << "AB_" << j << "^" << i;
                if (second_order) {
                    ASSERT_TRUE(identical(d.row(j * block + 1 + k + i), BA)) << "BA_" << j << "^" << i;
                }
            }
        }
        // With or without second order, the same A and B.
        const BaseSamples other = base_samples(saltelli_design(k, N, 3, !second_order), k, N, !second_order);
        EXPECT_TRUE(identical(other.A, s.A));
        EXPECT_TRUE(identical(other.B, s.B));
    }

    const BaseSamples s = base_samples(saltelli_design(k, N, 3), k, N);
    const MatrixXd& A = s.A;
    // A larger n_base extends the base samples of a smaller one.
    const BaseSamples bigger = base_samples(saltelli_design(k, 2 * N, 3), k, 2 * N);
    EXPECT_TRUE(identical(bigger.A.topRows(N), A));
    EXPECT_TRUE(identical(bigger.B.topRows(N), s.B));

    // The base-2 coordinate puts 4 of the 64 points in each sixteenth of [0, 1), as plain Halton
    // does (the permutations map distinct 6-digit prefixes to distinct ones). No value repeats.
    for (int c = 0; c < k; ++c) {
        std::vector<int> count(16, 0);
        for (int j = 0; j < N; ++j) ++count[static_cast<int>(16 * A(j, c))];
        if (c == 0) {
            for (int n : count) EXPECT_EQ(n, 4);
        }
        std::vector<double> values(A.col(c).data(), A.col(c).data() + N);
        std::sort(values.begin(), values.end());
        EXPECT_EQ(std::adjacent_find(values.begin(), values.end()), values.end());
    }
}

// The Ishigami function's analytic indices (Ishigami & Homma 1990; Sobol' & Levitan 1999), a = 7,
// b = 0.1; its only interaction is x1 with x3.
struct IshigamiIndices {
    double V, S1[3], ST[3], S13;
};
IshigamiIndices ishigami_indices() {
    constexpr double a = 7, b = 0.1;
    const double pi4 = std::pow(kPi, 4), pi8 = std::pow(kPi, 8);
    const double V1 = 0.5 * std::pow(1 + b * pi4 / 5, 2);
    const double V2 = a * a / 8;
    const double V13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
    const double V = V1 + V2 + V13;
    return {V, {V1 / V, V2 / V, 0}, {(V1 + V13) / V, V2 / V, V13 / V}, V13 / V};
}

TEST(SensitivityMethods, IshigamiIndicesMatchTheAnalyticValues) {
    constexpr double a = 7;
    const IshigamiIndices exact = ishigami_indices();
    const double V = exact.V;
    const double* S1 = exact.S1;
    const double* ST = exact.ST;
    ASSERT_NEAR(S1[0], 0.3139, 1e-4);
    ASSERT_NEAR(ST[2], 0.2437, 1e-4);
    ASSERT_NEAR(exact.S13, 0.2437, 1e-4);

    const int k = 3, N = 8192;
    const MatrixXd design = saltelli_design(k, N, 1);
    const SobolIndices s = sobol_indices(evaluate(design, ishigami), k, N, 200, 1);
    EXPECT_EQ(s.bootstrap_used, 200);
    EXPECT_NEAR(s.variance, V, 0.02 * V);
    EXPECT_NEAR(s.mean, a / 2, 0.05);  // E f = a/2
    for (int i = 0; i < k; ++i) {
        std::printf("  x%d: S1 %.4f [%.4f, %.4f] (analytic %.4f)   ST %.4f [%.4f, %.4f] "
                    "(analytic %.4f)\n",
                    i + 1, s.S1[i], s.S1_low[i], s.S1_high[i], S1[i], s.ST[i], s.ST_low[i],
                    s.ST_high[i], ST[i]);
        EXPECT_NEAR(s.S1[i], S1[i], 0.03) << "S1 of x" << i + 1;
        EXPECT_NEAR(s.ST[i], ST[i], 0.03) << "ST of x" << i + 1;
        EXPECT_LE(s.S1_low[i], S1[i]) << "S1 of x" << i + 1;
        EXPECT_GE(s.S1_high[i], S1[i]) << "S1 of x" << i + 1;
        EXPECT_LE(s.ST_low[i], ST[i]) << "ST of x" << i + 1;
        EXPECT_GE(s.ST_high[i], ST[i]) << "ST of x" << i + 1;
        // The intervals are informative: a few hundredths wide at this N, not the whole [0, 1].
        EXPECT_LT(s.S1_high[i] - s.S1_low[i], 0.15);
        EXPECT_LT(s.ST_high[i] - s.ST_low[i], 0.15);
        // SALib's half-widths: within the published values too, and about half the percentile
        // interval's width (the bootstrap estimates are close to normal here).
        EXPECT_LE(std::abs(s.S1[i] - S1[i]), s.S1_conf[i]) << "S1_conf of x" << i + 1;
        EXPECT_LE(std::abs(s.ST[i] - ST[i]), s.ST_conf[i]) << "ST_conf of x" << i + 1;
        EXPECT_NEAR(s.S1_conf[i], (s.S1_high[i] - s.S1_low[i]) / 2, 0.3 * s.S1_conf[i]);
        EXPECT_NEAR(s.ST_conf[i], (s.ST_high[i] - s.ST_low[i]) / 2, 0.3 * s.ST_conf[i]);
    }

    // Second order: S2_13 = V13 / V, the others 0; NaN on and below the diagonal, as SALib.
    ASSERT_EQ(s.S2.rows(), k);
    ASSERT_EQ(s.S2.cols(), k);
    const double S2[3][3] = {{0, 0, exact.S13}, {0, 0, 0}, {0, 0, 0}};
    for (int i = 0; i < k; ++i) {
        for (int l = 0; l < k; ++l) {
            if (l <= i) {
                EXPECT_TRUE(std::isnan(s.S2(i, l)) && std::isnan(s.S2_conf(i, l))) << i << l;
                continue;
            }
            std::printf("  S2 x%d x%d: %.4f +- %.4f [%.4f, %.4f] (analytic %.4f)\n", i + 1, l + 1,
                        s.S2(i, l), s.S2_conf(i, l), s.S2_low(i, l), s.S2_high(i, l), S2[i][l]);
            EXPECT_NEAR(s.S2(i, l), S2[i][l], 0.05) << "S2 of x" << i + 1 << " x" << l + 1;
            EXPECT_LE(std::abs(s.S2(i, l) - S2[i][l]), s.S2_conf(i, l)) << i << l;
            EXPECT_LE(s.S2_low(i, l), S2[i][l]) << i << l;
            EXPECT_GE(s.S2_high(i, l), S2[i][l]) << i << l;
            EXPECT_LT(s.S2_conf(i, l), 0.1);
        }
    }

    // Without second order: the same S1 and ST from the first k + 2 rows of each block.
    const MatrixXd first = saltelli_design(k, N, 1, false);
    const SobolIndices f = sobol_indices(evaluate(first, ishigami), k, N, 200, 1, 0.95, false);
    EXPECT_TRUE(identical(f.S1, s.S1));
    EXPECT_TRUE(identical(f.ST, s.ST));
    EXPECT_TRUE(identical(f.S1_conf, s.S1_conf));
    EXPECT_EQ(f.S2.size(), 0);
}

TEST(SensitivityMethods, NormalQuantileIsTheInverseOfPhi) {
    EXPECT_NEAR(ringjump::optim::normal_quantile(0.975), 1.959963984540054, 1e-12);
    EXPECT_NEAR(ringjump::optim::normal_quantile(0.5), 0, 1e-15);
    EXPECT_NEAR(ringjump::optim::normal_quantile(0.05), -1.6448536269514722, 1e-12);
    EXPECT_THROW(ringjump::optim::normal_quantile(1), std::invalid_argument);
}

TEST(SensitivityMethods, LinearFunctionIndicesAreTheSquaredCoefficientShares) {
    const VectorXd c = (VectorXd(4) << 1, -2, 3, 0).finished();
    const int k = 4, N = 4096;
    const MatrixXd design = saltelli_design(k, N, 1);
    // Far from zero mean, as a jump height is: the centring of f(B) must take care of it.
    const auto f = [&c](const VectorXd& x) { return 100 + c.dot(x); };
    const SobolIndices s = sobol_indices(evaluate(design, f), k, N, 100, 1);
    const VectorXd expected = c.array().square() / c.squaredNorm();
    for (int i = 0; i < k; ++i) {
        EXPECT_NEAR(s.S1[i], expected[i], 0.02) << i;
        EXPECT_NEAR(s.ST[i], expected[i], 0.02) << i;
        EXPECT_LE(s.S1_low[i], s.S1_high[i]);
        EXPECT_LE(s.ST_low[i], s.ST_high[i]);
    }
    EXPECT_NEAR(s.variance, c.squaredNorm() / 12, 0.02 * c.squaredNorm() / 12);
    EXPECT_NEAR(s.mean, 100 + c.sum() / 2, 0.01);
    // The zero coefficient changes no output: exactly zero, intervals too.
    EXPECT_EQ(s.S1[3], 0);
    EXPECT_EQ(s.ST[3], 0);
    EXPECT_EQ(s.ST_low[3], 0);
    EXPECT_EQ(s.ST_high[3], 0);
    // An additive function has no interactions.
    for (int i = 0; i < k; ++i) {
        for (int l = i + 1; l < k; ++l) {
            EXPECT_NEAR(s.S2(i, l), 0, 0.02) << i << l;
        }
    }
}

TEST(SensitivityMethods, FunctionOfOneVariableGetsAllTheVariance) {
    const int k = 5, N = 2048;
    const MatrixXd design = saltelli_design(k, N, 1);
    const auto f = [](const VectorXd& x) { return std::exp(2 * x[2]) + std::sin(7 * x[2]); };
    const SobolIndices s = sobol_indices(evaluate(design, f), k, N, 100, 1);
    EXPECT_NEAR(s.S1[2], 1, 0.02);
    EXPECT_NEAR(s.ST[2], 1, 0.02);
    for (int i = 0; i < k; ++i) {
        if (i == 2) continue;
        // f(AB_i) = f(A) exactly for the others.
        EXPECT_EQ(s.S1[i], 0) << i;
        EXPECT_EQ(s.ST[i], 0) << i;
        EXPECT_EQ(s.S1_low[i], 0) << i;
        EXPECT_EQ(s.S1_high[i], 0) << i;
        EXPECT_EQ(s.S1_conf[i], 0) << i;
        // A pair without x3: f(BA_i) = f(B) and f(AB_l) = f(A), so S2 is zero exactly.
        for (int l = i + 1; l < k; ++l) {
            if (l != 2) {
                EXPECT_EQ(s.S2(i, l), 0) << i << l;
            }
        }
    }
    // A pair with x3: no interaction of a function of x3 alone.
    EXPECT_NEAR(s.S2(1, 2), 0, 0.02);
    EXPECT_NEAR(s.S2(2, 4), 0, 0.02);
}

TEST(SensitivityMethods, SobolIndicesRejectBadInput) {
    const int k = 2, N = 8;
    const MatrixXd design = saltelli_design(k, N, 1);
    const VectorXd y = evaluate(design, [](const VectorXd& x) { return x[0] + x[1] * x[1]; });
    EXPECT_NO_THROW(sobol_indices(y, k, N, 10, 1));
    EXPECT_THROW(sobol_indices(y.head(y.size() - 1), k, N), std::invalid_argument);
    EXPECT_THROW(sobol_indices(y, k + 1, N), std::invalid_argument);
    EXPECT_THROW(sobol_indices(y, 0, N), std::invalid_argument);
    EXPECT_THROW(sobol_indices(y, k, 1), std::invalid_argument);
    EXPECT_THROW(sobol_indices(y, k, N, -1), std::invalid_argument);
    EXPECT_THROW(sobol_indices(y, k, N, 10, 1, 1.0), std::invalid_argument);
    VectorXd bad = y;
    bad[5] = std::nan("");
    EXPECT_THROW(sobol_indices(bad, k, N), std::invalid_argument);
    bad[5] = -INFINITY;
    EXPECT_THROW(sobol_indices(bad, k, N), std::invalid_argument);
    EXPECT_THROW(sobol_indices(VectorXd::Constant(y.size(), 3), k, N), std::invalid_argument);
    EXPECT_THROW(saltelli_design(0, N, 1), std::invalid_argument);
    EXPECT_THROW(saltelli_design(k, 1, 1), std::invalid_argument);

    // Without resamples, no intervals.
    const SobolIndices s = sobol_indices(y, k, N, 0, 1);
    EXPECT_EQ(s.bootstrap_used, 0);
    EXPECT_TRUE(std::isnan(s.S1_low[0]) && std::isnan(s.ST_high[1]));
    EXPECT_TRUE(std::isfinite(s.S1[0]));
}

// ---- Determinism and sharding -----------------------------------------------------------------

TEST(SensitivityMethods, DesignsDependOnlyOnTheirArguments) {
    const MatrixXd s1 = saltelli_design(3, 100, 42);
    const MatrixXd m1 = morris_design(3, 20, 4, 42);
    // Unrelated work in between changes nothing.
    (void)saltelli_design(5, 300, 7);
    (void)morris_design(6, 10, 6, 7);
    (void)sobol_indices(VectorXd::LinSpaced(800, 0, 1), 3, 100, 50, 9);
    EXPECT_TRUE(identical(saltelli_design(3, 100, 42), s1));
    EXPECT_TRUE(identical(morris_design(3, 20, 4, 42), m1));

    const MatrixXd s2 = saltelli_design(3, 100, 43);
    const MatrixXd m2 = morris_design(3, 20, 4, 43);
    EXPECT_FALSE(identical(s2, s1));
    EXPECT_FALSE(identical(m2, m1));
    EXPECT_GT((s2 - s1).cwiseAbs().minCoeff(), 0);  // every coordinate re-randomised

    // Recorded from this implementation: a change here changes the rows of running sharded studies
    // (machines with different builds would then evaluate different points).
    const MatrixXd golden = saltelli_design(2, 4, 1);
    EXPECT_EQ(golden(0, 0), 0.98001589171498737);
    EXPECT_EQ(golden(0, 1), 0.3789905955916395);
    // B_1: the last row of the second block of 2k + 2 = 6 rows (row 5 when B was a block of N).
    EXPECT_EQ(golden(11, 0), 0.042076735853834285);
    EXPECT_EQ(golden(11, 1), 0.40883062623162525);
    // Without second order the block has k + 2 = 4 rows; A and B are the same points.
    const MatrixXd golden_first = saltelli_design(2, 4, 1, false);
    EXPECT_EQ(golden_first(0, 0), 0.98001589171498737);
    EXPECT_EQ(golden_first(7, 1), 0.40883062623162525);
    const MatrixXd morris_golden = morris_design(3, 2, 4, 2);
    const int levels[24] = {2, 0, 0, 0, 2, 2, 0, 0, 1, 1, 1, 3,
                            0, 2, 2, 2, 3, 3, 1, 1, 0, 0, 0, 2};  // column-major, times p - 1
    for (int i = 0; i < 24; ++i) EXPECT_EQ(morris_golden.data()[i], levels[i] / 3.0) << i;
}

TEST(SensitivityMethods, ShardedEvaluationGivesTheSameIndices) {
    const int k = 3, N = 512;
    const auto f = [](const VectorXd& u) { return ishigami(u); };
    const MatrixXd design = saltelli_design(k, N, 5);
    const VectorXd all = evaluate(design, f);

    // Two machines, each regenerating the design from (k, N, seed) and evaluating its half.
    const Eigen::Index half = design.rows() / 2 + 7;  // not on a block boundary
    const VectorXd first = evaluate(saltelli_design(k, N, 5), f, 0, half);
    const VectorXd second = evaluate(saltelli_design(k, N, 5), f, half, design.rows());
    VectorXd joined(all.size());
    joined << first, second;
    ASSERT_TRUE(identical(joined, all));
    EXPECT_TRUE(identical(sobol_indices(joined, k, N, 50, 3), sobol_indices(all, k, N, 50, 3)));

    // The bootstrap is seeded: same seed, same intervals; another seed, other intervals.
    const SobolIndices s3 = sobol_indices(all, k, N, 50, 3), s4 = sobol_indices(all, k, N, 50, 4);
    EXPECT_TRUE(identical(s3.S1, s4.S1));
    EXPECT_FALSE(identical(s3.S1_low, s4.S1_low));

    const MatrixXd morris = morris_design(k, 30, 4, 5);
    const VectorXd y = evaluate(morris, f);
    VectorXd y_joined(y.size());
    y_joined << evaluate(morris_design(k, 30, 4, 5), f, 0, 50),
        evaluate(morris_design(k, 30, 4, 5), f, 50, morris.rows());
    const MorrisIndices a = morris_indices(morris, y, k, 30);
    const MorrisIndices b = morris_indices(morris_design(k, 30, 4, 5), y_joined, k, 30);
    EXPECT_TRUE(identical(a.mu, b.mu) && identical(a.mu_star, b.mu_star) &&
                identical(a.sigma, b.sigma));
}

// ---- Morris -----------------------------------------------------------------------------------

TEST(SensitivityMethods, MorrisDesignIsOneAtATimeOnTheGrid) {
    const int k = 5, r = 40, p = 6;
    const double delta = morris_delta(p);
    EXPECT_DOUBLE_EQ(delta, 0.6);
    const MatrixXd d = morris_design(k, r, p, 11);
    ASSERT_EQ(d.rows(), r * (k + 1));
    ASSERT_EQ(d.cols(), k);
    for (Eigen::Index i = 0; i < d.size(); ++i) {
        // Exactly the grid values i / (p - 1).
        EXPECT_EQ(d.data()[i], std::round(d.data()[i] * (p - 1)) / (p - 1)) << "off the grid";
        EXPECT_GE(d.data()[i], 0);
        EXPECT_LE(d.data()[i], 1);
    }
    int up = 0, down = 0;
    for (int t = 0; t < r; ++t) {
        std::vector<int> moves(k, 0);
        for (int s = 0; s < k; ++s) {
            const Eigen::Index row = t * (k + 1) + s;
            const VectorXd step = (d.row(row + 1) - d.row(row)).transpose();
            int changed = 0;
            for (int i = 0; i < k; ++i) {
                if (step[i] == 0) continue;
                ++changed;
                ++moves[i];
                EXPECT_NEAR(std::abs(step[i]), delta, 1e-15);
                (step[i] > 0 ? up : down)++;
            }
            EXPECT_EQ(changed, 1);
        }
        for (int m : moves) EXPECT_EQ(m, 1);
    }
    // Directions are random: both occur, about equally (200 steps).
    EXPECT_GT(up, 60);
    EXPECT_GT(down, 60);

    // Odd levels and two levels stay inside the cube.
    for (int levels : {2, 3, 5}) {
        const MatrixXd odd = morris_design(3, 10, levels, 1);
        EXPECT_GE(odd.minCoeff(), 0) << levels;
        EXPECT_LE(odd.maxCoeff(), 1) << levels;
    }
}

TEST(SensitivityMethods, MorrisRanksAKnownFunction) {
    const int k = 4, r = 50;
    const MatrixXd d = morris_design(k, r, 4, 1);
    const auto f = [](const VectorXd& x) { return 10 * x[0] + x[1] + 0 * x[2] + 5 * x[0] * x[3]; };
    const MorrisIndices m = morris_indices(d, evaluate(d, f), k, r);
    ASSERT_EQ(m.effects.rows(), r);
    // EE_1 = 10 + 5 x4, EE_2 = 1, EE_3 = 0, EE_4 = 5 x1.
    EXPECT_GT(m.mu_star[0], m.mu_star[3]);
    EXPECT_GT(m.mu_star[3], m.mu_star[1]);
    EXPECT_GT(m.mu_star[1], m.mu_star[2]);
    EXPECT_GE(m.mu_star[0], 10);
    EXPECT_LE(m.mu_star[0], 15);
    EXPECT_NEAR(m.mu_star[1], 1, 1e-12);
    EXPECT_NEAR(m.sigma[1], 0, 1e-12);
    EXPECT_EQ(m.mu_star[2], 0);
    EXPECT_EQ(m.sigma[2], 0);
    EXPECT_GT(m.sigma[0], 0.5);  // the interaction spreads the effects of x1 and x4
    EXPECT_GT(m.sigma[3], 0.5);
    EXPECT_DOUBLE_EQ(m.mu[0], m.mu_star[0]);  // all positive

    // SALib's mu_star_conf: z sd(mean |EE| over resampled trajectories) ~ z sd(|EE|) / sqrt(r);
    // the effects of x1 are all positive, so sd(|EE_1|) = sigma_1. Constant effects: zero.
    const double z = 1.959963984540054;
    EXPECT_NEAR(m.mu_star_conf[0], z * m.sigma[0] / std::sqrt(r), 0.25 * m.mu_star_conf[0]);
    EXPECT_NEAR(m.mu_star_conf[1], 0, 1e-12);
    EXPECT_EQ(m.mu_star_conf[2], 0);
    // The bootstrap is seeded; at 90 % the half-width is narrower.
    const MorrisIndices again = morris_indices(d, evaluate(d, f), k, r);
    EXPECT_EQ(again.mu_star_conf[0], m.mu_star_conf[0]);
    EXPECT_LT(morris_indices(d, evaluate(d, f), k, r, 100, 1, 0.9).mu_star_conf[0], m.mu_star_conf[0]);
    EXPECT_TRUE(std::isnan(morris_indices(d, evaluate(d, f), k, r, 1).mu_star_conf[0]));
}

TEST(SensitivityMethods, MorrisEffectsOfALinearFunctionAreItsCoefficients) {
    const VectorXd c = (VectorXd(5) << 3, -2, 0.5, 7, -1e-3).finished();
    const int k = 5, r = 25;
    const MatrixXd d = morris_design(k, r, 4, 2);
    const MorrisIndices m =
        morris_indices(d, evaluate(d, [&c](const VectorXd& x) { return 1e3 + c.dot(x); }), k, r);
    for (int i = 0; i < k; ++i) {
        EXPECT_NEAR(m.mu_star[i], std::abs(c[i]), 1e-10) << i;
        EXPECT_NEAR(m.mu[i], c[i], 1e-10) << i;
        EXPECT_NEAR(m.sigma[i], 0, 1e-10) << i;
    }
    // One trajectory: effects, but no spread to speak of.
    const MatrixXd one = morris_design(k, 1, 4, 2);
    const MorrisIndices m1 =
        morris_indices(one, evaluate(one, [&c](const VectorXd& x) { return c.dot(x); }), k, 1);
    EXPECT_NEAR(m1.mu[3], 7, 1e-12);
    EXPECT_TRUE(std::isnan(m1.sigma[3]));
}

TEST(SensitivityMethods, MorrisRejectsBadInput) {
    const int k = 3, r = 4;
    const MatrixXd d = morris_design(k, r, 4, 1);
    const VectorXd y = evaluate(d, [](const VectorXd& x) { return x.sum(); });
    EXPECT_NO_THROW(morris_indices(d, y, k, r));
    EXPECT_THROW(morris_design(0, r, 4, 1), std::invalid_argument);
    EXPECT_THROW(morris_design(k, 0, 4, 1), std::invalid_argument);
    EXPECT_THROW(morris_design(k, r, 1, 1), std::invalid_argument);
    EXPECT_THROW(morris_delta(1), std::invalid_argument);
    EXPECT_THROW(morris_indices(d, y.head(y.size() - 1), k, r), std::invalid_argument);
    EXPECT_THROW(morris_indices(d, y, k, r + 1), std::invalid_argument);
    EXPECT_THROW(morris_indices(d.leftCols(2), y, k, r), std::invalid_argument);
    VectorXd bad = y;
    bad[3] = std::nan("");
    EXPECT_THROW(morris_indices(d, bad, k, r), std::invalid_argument);
    bad[3] = INFINITY;
    EXPECT_THROW(morris_indices(d, bad, k, r), std::invalid_argument);

    // Not a Morris design: a step moving two coordinates, or none.
    MatrixXd two = d;
    const int still = two(1, 0) == two(0, 0) ? 0 : 1;  // a coordinate the first step keeps
    two(1, still) += 0.01;
    EXPECT_THROW(morris_indices(two, y, k, r), std::invalid_argument);
    MatrixXd none = d;
    none.row(1) = none.row(0);
    EXPECT_THROW(morris_indices(none, y, k, r), std::invalid_argument);
    // A Saltelli design is not a Morris design.
    EXPECT_THROW(morris_indices(saltelli_design(k, 4, 1).topRows(r * (k + 1)), y, k, r),
                 std::invalid_argument);
}
