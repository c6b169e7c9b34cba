#include <ringjump/sim/model/cyclic_band.hpp>

#include <algorithm>
#include <stdexcept>

namespace ringjump {

void CyclicBandSolver::resize(int n, int p) {
    if (p < 1 || p > 4 || n <= 2 * p + 1)
        throw std::invalid_argument("CyclicBandSolver: half-bandwidth 1 to 4 and n > 2 p + 1");
    n_ = n;
    p_ = p;
    m_ = n - p;
    upper_.assign(static_cast<std::size_t>(n) * (p + 1), 0.0);
    lower_.assign(static_cast<std::size_t>(m_) * p, 0.0);
    border_.assign(static_cast<std::size_t>(m_) * p, 0.0);
    inverse_pivot_.assign(n, 0.0);
    schur_.assign(static_cast<std::size_t>(p) * p, 0.0);
    border_work_.assign(static_cast<std::size_t>(m_) * p, 0.0);
}

void CyclicBandSolver::clear() { std::fill(upper_.begin(), upper_.end(), 0.0); }

void CyclicBandSolver::set(int i, int j, double value) {
    const int w = p_ + 1;
    const int ahead = ((j - i) % n_ + n_) % n_;  // j is ahead of i by this much
    if (ahead <= p_) upper_[static_cast<std::size_t>(i) * w + ahead] = value;
    else upper_[static_cast<std::size_t>(j) * w + (n_ - ahead)] = value;
}

// L D L^T without square roots: the pivots' reciprocals are the only divisions, one a row, on
// the chain from one row to the next. Row i of the band part, with W(i, j) = L(i, j) D(j):
//   W(i, i-q) = A(i, i-q) - sum_{r > q} W(i, i-r) L(i-q, i-r),   L(i, i-q) = W(i, i-q) / D(i-q)
//   D(i) = A(i, i) - sum_q W(i, i-q) L(i, i-q)
// and of the border, the last p rows, filled in along the way (their W is L^-1 C, column by
// column; the rows are independent chains, so they ride along at little cost):
//   W_c(i) = C(i, c) - sum_q L(i, i-q) W_c(i-q),   L(m+c, i) = W_c(i) / D(i)
//   S = D_corner - sum_i L(m+c1, i) W_c2(i), factorised the same way once the band is done.
template <int P>
bool CyclicBandSolver::factorize_fixed() {
    constexpr int W = P + 1;
    const int n = n_, m = m_;
    // The arrays are distinct: tell the compiler, so that a store into one does not make it
    // reload the others.
    const double* __restrict a = upper_.data();
    double* __restrict l = lower_.data();
    double* __restrict b = border_.data();
    double* __restrict wb = border_work_.data();
    double* __restrict pivot = inverse_pivot_.data();
    double schur[P][P];
    for (int c1 = 0; c1 < P; ++c1)
        for (int c2 = c1; c2 < P; ++c2) schur[c1][c2] = a[(m + c1) * W + (c2 - c1)];

    // One row; `Full`: i >= P, so that every neighbour exists and the loops have fixed bounds.
    // `Ends`: i within P of either end, where the border's entries of A are nonzero.
    // Each sum subtracts its newest term last (the one that waits on the row before, and so on
    // its pivot's division): the chain from one row's pivot to the next is then a multiply, one
    // multiply-add and the division, and the other terms are ready before it.
    auto row = [&]<bool Full, bool Ends>(int i) {
        const int reach = Full ? P : i;
        double w[P + 1] = {};
        for (int q = reach; q >= 1; --q) {
            const int j = i - q;
            double s = a[j * W + q];
            for (int r = reach; r > q; --r) s -= w[r] * l[j * P + (r - q - 1)];
            w[q] = s;
            l[i * P + (q - 1)] = s * pivot[j];
        }
        double d = a[i * W];
        for (int q = reach; q >= 1; --q) d -= w[q] * l[i * P + (q - 1)];
        if (!(d > 0) || !(d < 1e300)) return false;  // not positive definite, or not finite
        pivot[i] = 1.0 / d;
        double wc[P] = {};
        if constexpr (Ends) {
            // A(i, m + c): in row i's upper band when m + c is at most P ahead of i, in row
            // (m + c)'s when i is at most P ahead of it cyclically (the wrap).
            for (int c = 0; c < P; ++c) {
                const int ahead = m + c - i, wrapped = i + n - (m + c);
                wc[c] = ahead <= P ? a[i * W + ahead] : wrapped <= P ? a[(m + c) * W + wrapped] : 0.0;
            }
        }
        for (int q = reach; q >= 1; --q) {
            const double lq = l[i * P + (q - 1)];
            for (int c = 0; c < P; ++c) wc[c] -= lq * wb[(i - q) * P + c];
        }
        for (int c = 0; c < P; ++c) {
            wb[i * P + c] = wc[c];
            b[i * P + c] = wc[c] * pivot[i];
        }
        for (int c1 = 0; c1 < P; ++c1)
            for (int c2 = c1; c2 < P; ++c2) schur[c1][c2] -= b[i * P + c1] * wc[c2];
        return true;
    };
    for (int i = 0; i < P; ++i)
        if (!row.template operator()<false, true>(i)) return false;
    for (int i = P; i < m - P; ++i)
        if (!row.template operator()<true, false>(i)) return false;
    for (int i = std::max(P, m - P); i < m; ++i)
        if (!row.template operator()<true, true>(i)) return false;

    // The Schur complement, L_S D_S L_S^T, in schur_ (row c, column c' < c) and the last pivots.
    double* ls = schur_.data();
    for (int c = 0; c < P; ++c) {
        double w[P] = {};
        for (int k = 0; k < c; ++k) {
            double s = schur[k][c];
            for (int r = 0; r < k; ++r) s -= w[r] * ls[k * P + r];
            w[k] = s;
            ls[c * P + k] = s * pivot[m + k];
        }
        double d = schur[c][c];
        for (int k = 0; k < c; ++k) d -= w[k] * ls[c * P + k];
        if (!(d > 0) || !(d < 1e300)) return false;
        pivot[m + c] = 1.0 / d;
    }
    return true;
}

bool CyclicBandSolver::factorize() {
    switch (p_) {
        case 1: return factorize_fixed<1>();
        case 2: return factorize_fixed<2>();
        case 3: return factorize_fixed<3>();
        case 4: return factorize_fixed<4>();
    }
    return false;
}

// L y = r (y left in z), then D^-1, then L^T z = y. The border's P sums ride along the forward
// pass; in each band row the newest unknown is subtracted last, so that the chain from one row
// to the next is one multiply-add.
template <int P>
void CyclicBandSolver::solve_fixed(double* __restrict z) const {
    const int m = m_;
    const double* __restrict l = lower_.data();
    const double* __restrict b = border_.data();
    const double* __restrict pivot = inverse_pivot_.data();
    const double* __restrict ls = schur_.data();
    double tail[P];
    for (int c = 0; c < P; ++c) tail[c] = z[m + c];
    auto forward_row = [&](int i, int reach) {
        double s = z[i];
        for (int q = reach; q >= 1; --q) s -= l[i * P + (q - 1)] * z[i - q];
        z[i] = s;
        for (int c = 0; c < P; ++c) tail[c] -= b[i * P + c] * s;
    };
    for (int i = 0; i < P; ++i) forward_row(i, i);
    for (int i = P; i < m; ++i) forward_row(i, P);
    for (int c = 0; c < P; ++c)
        for (int k = 0; k < c; ++k) tail[c] -= ls[c * P + k] * tail[k];
    for (int c = 0; c < P; ++c) tail[c] *= pivot[m + c];
    for (int c = P - 1; c >= 0; --c)
        for (int k = c + 1; k < P; ++k) tail[c] -= ls[k * P + c] * tail[k];
    for (int c = 0; c < P; ++c) z[m + c] = tail[c];
    auto backward_row = [&](int i, int reach) {
        double s = z[i] * pivot[i];
        for (int c = 0; c < P; ++c) s -= b[i * P + c] * tail[c];
        for (int q = reach; q >= 1; --q) s -= l[(i + q) * P + (q - 1)] * z[i + q];
        z[i] = s;
    };
    for (int i = m - 1; i >= m - P; --i) backward_row(i, m - 1 - i);
    for (int i = m - P - 1; i >= 0; --i) backward_row(i, P);
}

void CyclicBandSolver::solve(Eigen::Ref<Eigen::VectorXd> rhs) const {
    switch (p_) {
        case 1: solve_fixed<1>(rhs.data()); break;
        case 2: solve_fixed<2>(rhs.data()); break;
        case 3: solve_fixed<3>(rhs.data()); break;
        case 4: solve_fixed<4>(rhs.data()); break;
    }
}

}  // namespace ringjump
