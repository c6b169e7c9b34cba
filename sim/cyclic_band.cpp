#include "cyclic_band.hpp"

#include <cmath>

namespace ringjump {

void CyclicBandSolver::resize(int n, int p) {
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

bool CyclicBandSolver::factorize() {
    const int w = p_ + 1;
    // Band Cholesky of B: L(i, i-k) overwrites B(i, i-k).
    for (int i = 0; i < m_; ++i) {
        for (int k = p_; k >= 0; --k) {
            const int j = i - k;
            if (j < 0) continue;
            double sum = band_[i * w + k];
            for (int q = 1; q + k <= p_ && j - q >= 0; ++q)  // sum over L(i, j-q) L(j, j-q)
                sum -= band_[i * w + k + q] * band_[j * w + q];
            if (k == 0) {
                if (!(sum > 0)) return false;
                band_[i * w] = std::sqrt(sum);
            } else {
                band_[i * w + k] = sum / band_[j * w];
            }
        }
    }
    for (int c = 0; c < p_; ++c) {
        solved_border_.col(c) = border_.col(c);
        band_solve(solved_border_.col(c).data());
    }
    schur_ = corner_;
    schur_.noalias() -= border_.transpose() * solved_border_;
    schur_factor_.compute(schur_);
    return schur_factor_.info() == Eigen::Success;
}

void CyclicBandSolver::band_solve(double* x) const {
    const int w = p_ + 1;
    for (int i = 0; i < m_; ++i) {  // L y = x
        double sum = x[i];
        for (int k = 1; k <= p_ && i - k >= 0; ++k) sum -= band_[i * w + k] * x[i - k];
        x[i] = sum / band_[i * w];
    }
    for (int i = m_ - 1; i >= 0; --i) {  // L^T z = y
        double sum = x[i];
        for (int k = 1; k <= p_ && i + k < m_; ++k) sum -= band_[(i + k) * w + k] * x[i + k];
        x[i] = sum / band_[i * w];
    }
}

void CyclicBandSolver::solve(Eigen::Ref<Eigen::VectorXd> rhs) const {
    band_solve(rhs.data());  // y = B^-1 r1
    auto z2 = work_.head(p_);
    z2.noalias() = -border_.transpose() * rhs.head(m_);
    z2 += rhs.tail(p_);
    schur_factor_.solveInPlace(z2);
    rhs.head(m_).noalias() -= solved_border_ * z2;
    rhs.tail(p_) = z2;
}

}  // namespace ringjump
