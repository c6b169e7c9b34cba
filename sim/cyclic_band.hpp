// Direct solver for symmetric positive definite cyclic band matrices: nonzero only where the
// cyclic distance |i - j| mod N is at most p. Such are the matrices of a closed ring's
// constraints (p = 1), bending damper (p = 2) and of both coupled with the contacts (p = 4,
// velocity_stage.hpp). O(N p^2) to factorise, O(N p) to solve, no
// allocation after the first use at a given size.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace ringjump {

class CyclicBandSolver {
public:
    // Starts a matrix of size n and half-bandwidth p (1 to 4; n > 2 p + 1), all zero.
    void resize(int n, int p);
    [[nodiscard]] int size() const { return n_; }
    // Sets A(i, j) = A(j, i) = value for cyclic distance of i, j at most p.
    void set(int i, int j, double value);
    // Sets the whole matrix from its upper band: upper[r (p + 1) + k] = A(r, (r + k) mod n).
    void set_upper_band(const double* upper);
    // Cholesky factorisation; false if the matrix is not positive definite.
    bool factorize();
    // Solves A z = rhs in place.
    void solve(Eigen::Ref<Eigen::VectorXd> rhs) const;

private:
    // The matrix as [[B, C], [C^T, D]] with B = L L^T the first m = n - p rows (banded, no
    // wrap), D the last p: z2 = S^-1 (r2 - C^T B^-1 r1) with S = D - C^T B^-1 C, and
    // z1 = B^-1 (r1 - C z2). L^-1 in place on `columns` vectors of length m, one after another.
    void forward(double* x, int columns) const;
    int n_ = 0, p_ = 0, m_ = 0;
    std::vector<double> band_;   // B: band_[i * (p + 1) + k] = B(i, i - k); then its Cholesky L
    std::vector<double> inverse_diagonal_;  // 1 / L(i, i)
    Eigen::MatrixXd border_;     // C, m x p
    Eigen::MatrixXd corner_;     // D, p x p
    Eigen::MatrixXd solved_border_;  // Y = L^-1 C
    Eigen::MatrixXd schur_;          // S
    Eigen::LLT<Eigen::MatrixXd> schur_factor_;
    mutable Eigen::VectorXd work_;
};

}  // namespace ringjump
