#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <ringjump/sim/model/cyclic_band.hpp>

namespace ringjump {
namespace {

// A random symmetric positive definite cyclic band matrix, dense, and the same in the solver.
Eigen::MatrixXd random_cyclic_band(int n, int p, CyclicBandSolver& solver, unsigned seed) {
    std::srand(seed);
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
        for (int k = 1; k <= p; ++k) {
            const int j = (i + k) % n;
            a(i, j) = a(j, i) = Eigen::VectorXd::Random(1)(0);
        }
    for (int i = 0; i < n; ++i) a(i, i) = 2.0 * p + 1.0 + std::abs(Eigen::VectorXd::Random(1)(0));
    solver.resize(n, p);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k <= p; ++k) solver.set(i, (i + k) % n, a(i, (i + k) % n));
    return a;
}

TEST(CyclicBand, SolvesLikeADenseCholesky) {
    for (int p : {1, 2, 3, 4})
        for (int n : {2 * p + 2, 13, 64, 257}) {
            CyclicBandSolver solver;
            const Eigen::MatrixXd a = random_cyclic_band(n, p, solver, 7u * n + p);
            ASSERT_TRUE(solver.factorize());
            const Eigen::VectorXd rhs = Eigen::VectorXd::Random(n);
            Eigen::VectorXd z = rhs;
            solver.solve(z);
            const Eigen::VectorXd dense = a.llt().solve(rhs);
            EXPECT_LT((z - dense).norm(), 1e-12 * dense.norm()) << "n = " << n << ", p = " << p;
            EXPECT_LT((a * z - rhs).norm(), 1e-12 * rhs.norm());
        }
}

TEST(CyclicBand, RefusesAnIndefiniteMatrix) {
    CyclicBandSolver solver;
    solver.resize(10, 1);
    for (int i = 0; i < 10; ++i) {
        solver.set(i, i, 1.0);
        solver.set(i, (i + 1) % 10, 2.0);  // not diagonally dominant: indefinite
    }
    EXPECT_FALSE(solver.factorize());
}

}  // namespace
}  // namespace ringjump
