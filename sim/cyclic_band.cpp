#include "cyclic_band.hpp"

#include <cmath>
#include <stdexcept>

namespace ringjump {

void CyclicBandSolver::resize(int n, int p) {
    if (p < 1 || p > 4 || n <= 2 * p + 1)
        throw std::invalid_argument("CyclicBandSolver: half-bandwidth 1 to 4 and n > 2 p + 1");
    n_ = n;
    p_ = p;
    m_ = n - p;
    band_.assign(static_cast<std::size_t>(m_) * (p + 1), 0.0);
    border_.setZero(m_, p);
    corner_.setZero(p, p);
    solved_border_.resize(m_, p);
    schur_.resize(p, p);
    work_.resize(n);
}

void CyclicBandSolver::set(int i, int j, double value) {
    if (i < j) std::swap(i, j);  // i >= j
    if (i >= m_ && j >= m_) {
        corner_(i - m_, j - m_) = corner_(j - m_, i - m_) = value;
    } else if (i >= m_) {
        border_(j, i - m_) = value;
    } else {
        band_[static_cast<std::size_t>(i) * (p_ + 1) + (i - j)] = value;
    }
}

namespace {

// Band Cholesky of B in place, L(i, i-k) overwriting B(i, i-k); P is the half-bandwidth.
template <int P>
bool band_cholesky(std::vector<double>& band, int m) {
    constexpr int w = P + 1;
    double* b = band.data();
    for (int i = 0; i < m; ++i) {
        for (int k = P; k >= 0; --k) {
            const int j = i - k;
            if (j < 0) continue;
            double sum = b[i * w + k];
            for (int q = 1; q + k <= P && j - q >= 0; ++q)  // sum over L(i, j-q) L(j, j-q)
                sum -= b[i * w + k + q] * b[j * w + q];
            if (k == 0) {
                if (!(sum > 0)) return false;
                b[i * w] = std::sqrt(sum);
            } else {
                b[i * w + k] = sum / b[j * w];
            }
        }
    }
    return true;
}

// B^-1 x in place for R right-hand sides at once (column c at x + c * stride), from B's band
// Cholesky factor: forward then back substitution. The R columns are independent chains, so
// they run side by side. `inverse` holds the reciprocals of L's diagonal.
template <int P, int R>
void band_substitute(const std::vector<double>& band, const std::vector<double>& inverse, int m,
                     double* x, int stride) {
    constexpr int w = P + 1;
    const double* b = band.data();
    const double* d = inverse.data();
    for (int i = 0; i < m; ++i) {  // L y = x
        const int reach = i < P ? i : P;
        for (int c = 0; c < R; ++c) {
            double* xc = x + c * stride;
            double sum = xc[i];
            if (reach == P) {
                for (int k = 1; k <= P; ++k) sum -= b[i * w + k] * xc[i - k];
            } else {
                for (int k = 1; k <= reach; ++k) sum -= b[i * w + k] * xc[i - k];
            }
            xc[i] = sum * d[i];
        }
    }
    for (int i = m - 1; i >= 0; --i) {  // L^T z = y
        const int reach = m - 1 - i < P ? m - 1 - i : P;
        for (int c = 0; c < R; ++c) {
            double* xc = x + c * stride;
            double sum = xc[i];
            if (reach == P) {
                for (int k = 1; k <= P; ++k) sum -= b[(i + k) * w + k] * xc[i + k];
            } else {
                for (int k = 1; k <= reach; ++k) sum -= b[(i + k) * w + k] * xc[i + k];
            }
            xc[i] = sum * d[i];
        }
    }
}

template <int P>
void band_substitute_all(const std::vector<double>& band, const std::vector<double>& inverse,
                         int m, double* x, int stride, int columns) {
    if (columns == P) band_substitute<P, P>(band, inverse, m, x, stride);
    else
        for (int c = 0; c < columns; ++c) band_substitute<P, 1>(band, inverse, m, x + c * stride, stride);
}

}  // namespace

bool CyclicBandSolver::factorize() {
    bool ok = false;
    switch (p_) {
        case 1: ok = band_cholesky<1>(band_, m_); break;
        case 2: ok = band_cholesky<2>(band_, m_); break;
        case 3: ok = band_cholesky<3>(band_, m_); break;
        case 4: ok = band_cholesky<4>(band_, m_); break;
    }
    if (!ok) return false;
    inverse_diagonal_.resize(m_);
    for (int i = 0; i < m_; ++i) inverse_diagonal_[i] = 1.0 / band_[i * (p_ + 1)];
    solved_border_ = border_;
    band_solve(solved_border_.data(), p_);  // all p columns in one pass
    schur_ = corner_;
    schur_.noalias() -= border_.transpose() * solved_border_;
    schur_factor_.compute(schur_);
    return schur_factor_.info() == Eigen::Success;
}

void CyclicBandSolver::band_solve(double* x, int columns) const {
    switch (p_) {
        case 1: band_substitute_all<1>(band_, inverse_diagonal_, m_, x, m_, columns); break;
        case 2: band_substitute_all<2>(band_, inverse_diagonal_, m_, x, m_, columns); break;
        case 3: band_substitute_all<3>(band_, inverse_diagonal_, m_, x, m_, columns); break;
        case 4: band_substitute_all<4>(band_, inverse_diagonal_, m_, x, m_, columns); break;
    }
}

void CyclicBandSolver::solve(Eigen::Ref<Eigen::VectorXd> rhs) const {
    band_solve(rhs.data(), 1);  // y = B^-1 r1
    auto z2 = work_.head(p_);
    z2.noalias() = -border_.transpose() * rhs.head(m_);
    z2 += rhs.tail(p_);
    schur_factor_.solveInPlace(z2);
    rhs.head(m_).noalias() -= solved_border_ * z2;
    rhs.tail(p_) = z2;
}

}  // namespace ringjump
