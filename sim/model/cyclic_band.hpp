// Direct solver for symmetric positive definite cyclic band matrices: nonzero only where the
// cyclic distance |i - j| mod N is at most p. Such are the matrices of a closed ring's
// constraints (p = 1), bending damper (p = 2) and of both coupled with the contacts (p = 4,
// velocity_stage.hpp). O(N p^2) to factorise, O(N p) to solve, no allocation after the first
// use at a given size.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace ringjump {

class CyclicBandSolver {
public:
    // Starts a matrix of size n and half-bandwidth p (1 to 4; n > 2 p + 1), all zero.
    void resize(int n, int p);
    [[nodiscard]] int size() const { return n_; }
    [[nodiscard]] int bandwidth() const { return p_; }
    // The matrix by its upper band, to be filled in place: upper_band()[r (p + 1) + k] is
    // A(r, (r + k) mod n), k = 0..p. clear() zeroes it.
    [[nodiscard]] double* upper_band() { return upper_.data(); }
    void clear();
    // Sets A(i, j) = A(j, i) = value for cyclic distance of i, j at most p.
    void set(int i, int j, double value);
    // L D L^T factorisation of the matrix as set; false if it is not positive definite (or
    // not finite). The band itself is kept, so it may be refactorised after a change.
    bool factorize();
    // Solves A z = rhs in place with the last factorisation.
    void solve(Eigen::Ref<Eigen::VectorXd> rhs) const;

private:
    // Natural order: the first m = n - p rows are banded, the last p rows (the wrap) fill in.
    // L is unit lower triangular: its band rows in lower_ (lower_[i p + q - 1] = L(i, i - q)),
    // its last p rows in border_ (border_[j p + c] = L(m + c, j)), and the factor of the
    // p x p Schur complement that remains in schur_ (unit lower, row-major) and its pivots.
    template <int P>
    bool factorize_fixed();
    template <int P>
    void solve_fixed(double* __restrict z) const;

    int n_ = 0, p_ = 0, m_ = 0;
    std::vector<double> upper_;      // A's upper band, n x (p + 1)
    std::vector<double> lower_;      // L's band, m x p
    std::vector<double> inverse_pivot_;  // 1 / D(i), n (the last p: the Schur complement's)
    std::vector<double> border_;     // L's last p rows, m x p
    std::vector<double> schur_;      // p x p
    std::vector<double> border_work_;  // L D's last p rows while factorising, m x p
};

}  // namespace ringjump
