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

// One row i of the band Cholesky of B in place, L(i, i-k) overwriting B(i, i-k), P the
// half-bandwidth; the reciprocal of L(i, i) goes to d[i], so a row costs one square root and
// one division. `Full`: i >= P, so every index is in range and the loops have fixed bounds.
template <int P, bool Full>
bool band_cholesky_row(double* b, double* d, int i) {
    constexpr int w = P + 1;
    for (int k = P; k >= 0; --k) {
        const int j = i - k;
        if (!Full && j < 0) continue;
        double sum = b[i * w + k];
        for (int q = 1; q + k <= P; ++q) {  // sum over L(i, j-q) L(j, j-q)
            if (!Full && j - q < 0) break;
            sum -= b[i * w + k + q] * b[j * w + q];
        }
        if (k > 0) {
            b[i * w + k] = sum * d[j];
        } else {
            if (!(sum > 0)) return false;
            b[i * w] = std::sqrt(sum);
            d[i] = 1.0 / b[i * w];
        }
    }
    return true;
}

template <int P>
bool band_cholesky(std::vector<double>& band, std::vector<double>& inverse, int m) {
    double* b = band.data();
    double* d = inverse.data();
    for (int i = 0; i < P && i < m; ++i)
        if (!band_cholesky_row<P, false>(b, d, i)) return false;
    for (int i = P; i < m; ++i)
        if (!band_cholesky_row<P, true>(b, d, i)) return false;
    return true;
}

// L y = x in place for R right-hand sides at once (column c at x + c * stride), L being B's
// band Cholesky factor. The R columns are independent chains, so they run side by side.
template <int P, int R>
void forward_substitute(const double* b, const double* d, int m, double* x, int stride) {
    constexpr int w = P + 1;
    for (int i = 0; i < m; ++i) {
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
}

// L^T z = y in place, one right-hand side.
template <int P>
void back_substitute(const double* b, const double* d, int m, double* x) {
    constexpr int w = P + 1;
    for (int i = m - 1; i >= 0; --i) {
        const int reach = m - 1 - i < P ? m - 1 - i : P;
        double sum = x[i];
        if (reach == P) {
            for (int k = 1; k <= P; ++k) sum -= b[(i + k) * w + k] * x[i + k];
        } else {
            for (int k = 1; k <= reach; ++k) sum -= b[(i + k) * w + k] * x[i + k];
        }
        x[i] = sum * d[i];
    }
}

}  // namespace

bool CyclicBandSolver::factorize() {
    inverse_diagonal_.resize(m_);
    bool ok = false;
    switch (p_) {
        case 1: ok = band_cholesky<1>(band_, inverse_diagonal_, m_); break;
        case 2: ok = band_cholesky<2>(band_, inverse_diagonal_, m_); break;
        case 3: ok = band_cholesky<3>(band_, inverse_diagonal_, m_); break;
        case 4: ok = band_cholesky<4>(band_, inverse_diagonal_, m_); break;
    }
    if (!ok) return false;
    // S = D - C^T B^-1 C = D - Y^T Y with Y = L^-1 C: one forward pass over all p columns.
    solved_border_ = border_;
    forward(solved_border_.data(), p_);
    for (int c = 0; c < p_; ++c)  // p <= 4 columns of length m: plain dot products
        for (int r = c; r < p_; ++r)
            schur_(r, c) = schur_(c, r) =
                corner_(r, c) - solved_border_.col(r).dot(solved_border_.col(c));
    schur_factor_.compute(schur_);
    return schur_factor_.info() == Eigen::Success;
}

void CyclicBandSolver::forward(double* x, int columns) const {
    const double* b = band_.data();
    const double* d = inverse_diagonal_.data();
    if (columns == p_) {  // the border's columns, side by side
        switch (p_) {
            case 1: forward_substitute<1, 1>(b, d, m_, x, m_); return;
            case 2: forward_substitute<2, 2>(b, d, m_, x, m_); return;
            case 3: forward_substitute<3, 3>(b, d, m_, x, m_); return;
            case 4: forward_substitute<4, 4>(b, d, m_, x, m_); return;
        }
    }
    for (int c = 0; c < columns; ++c) {
        double* column = x + static_cast<std::ptrdiff_t>(c) * m_;
        switch (p_) {
            case 1: forward_substitute<1, 1>(b, d, m_, column, m_); break;
            case 2: forward_substitute<2, 1>(b, d, m_, column, m_); break;
            case 3: forward_substitute<3, 1>(b, d, m_, column, m_); break;
            case 4: forward_substitute<4, 1>(b, d, m_, column, m_); break;
        }
    }
}

void CyclicBandSolver::solve(Eigen::Ref<Eigen::VectorXd> rhs) const {
    // With y1 = L^-1 r1: z2 = S^-1 (r2 - Y^T y1), then z1 = L^-T (y1 - Y z2).
    forward(rhs.data(), 1);
    auto z2 = work_.head(p_);
    for (int c = 0; c < p_; ++c) z2(c) = rhs(m_ + c) - solved_border_.col(c).dot(rhs.head(m_));
    schur_factor_.solveInPlace(z2);
    for (int c = 0; c < p_; ++c) rhs.head(m_) -= z2(c) * solved_border_.col(c);
    rhs.tail(p_) = z2;
    const double* b = band_.data();
    const double* d = inverse_diagonal_.data();
    switch (p_) {
        case 1: back_substitute<1>(b, d, m_, rhs.data()); break;
        case 2: back_substitute<2>(b, d, m_, rhs.data()); break;
        case 3: back_substitute<3>(b, d, m_, rhs.data()); break;
        case 4: back_substitute<4>(b, d, m_, rhs.data()); break;
    }
}

void CyclicBandSolver::set_upper_band(const double* upper) {
    const int w = p_ + 1;
    for (int r = 0; r < n_; ++r)
        for (int k = 0; k <= p_; ++k) {
            const double value = upper[static_cast<std::size_t>(r) * w + k];
            if (r + k < m_) band_[static_cast<std::size_t>(r + k) * w + k] = value;  // in B
            else set(r, (r + k) % n_, value);  // border or corner
        }
}

}  // namespace ringjump
