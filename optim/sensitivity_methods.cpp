#include "sensitivity_methods.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace ringjump::optim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require(bool condition, const char* where, const std::string& message) {
    if (!condition) throw std::invalid_argument(std::string(where) + ": " + message);
}

// Uniform on {0, .., n-1} from the raw 64-bit output, so the stream is the same with every
// standard library (std::uniform_int_distribution's algorithm is unspecified). Rejects the
// 2^64 mod n lowest outputs, which would favour small values.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
    const std::uint64_t threshold = (std::uint64_t{0} - n) % n;
    for (;;) {
        const std::uint64_t x = rng();
        if (x >= threshold) return x % n;
    }
}

template <class T>
void shuffle(std::vector<T>& v, std::mt19937_64& rng) {
    // Fisher-Yates, written out because std::shuffle's use of the generator is unspecified.
    for (std::size_t i = v.size(); i > 1; --i) {
        std::swap(v[i - 1], v[uniform_below(rng, i)]);
    }
}

std::vector<int> first_primes(int count) {
    std::vector<int> primes;
    for (int candidate = 2; static_cast<int>(primes.size()) < count; ++candidate) {
        bool prime = true;
        for (int p : primes) {
            if (p * p > candidate) break;
            if (candidate % p == 0) {
                prime = false;
                break;
            }
        }
        if (prime) primes.push_back(candidate);
    }
    return primes;
}

// One coordinate of the randomised Halton sequence: base b, and a permutation of the digits
// 0..b-1 for each of the digit positions that reach double precision (b^-digits <= 2^-53), so the
// infinite tail of permuted zeros beyond the index's own digits is carried as far as it matters.
struct ScrambledRadicalInverse {
    int base = 2;
    std::vector<std::vector<int>> permutation;  // [digit position][digit]

    ScrambledRadicalInverse(int b, std::mt19937_64& rng) : base(b) {
        int digits = 0;
        for (double scale = 1; scale > 0x1p-53; scale /= b) ++digits;
        permutation.resize(digits);
        for (std::vector<int>& pi : permutation) {
            pi.resize(b);
            std::iota(pi.begin(), pi.end(), 0);
            shuffle(pi, rng);
        }
    }

    [[nodiscard]] double operator()(std::uint64_t index) const {
        // Digits a_0 (least significant) .. a_{D-1} of the index; the point is
        // sum_j pi_j(a_j) b^-(j+1), summed from its smallest term (Horner) for accuracy.
        const int digits = static_cast<int>(permutation.size());
        std::vector<int> a(digits, 0);
        for (int j = 0; j < digits && index > 0; ++j) {
            a[j] = static_cast<int>(index % base);
            index /= base;
        }
        double x = 0;
        for (int j = digits - 1; j >= 0; --j) x = (x + permutation[j][a[j]]) / base;
        // All digits b-1 would be 1 - b^-D, which may round up to 1.
        return std::min(x, 1 - 0x1p-53);
    }
};

void require_finite_outputs(const Eigen::VectorXd& outputs, const char* where) {
    for (Eigen::Index r = 0; r < outputs.size(); ++r) {
        require(std::isfinite(outputs[r]), where,
                "output " + std::to_string(r) + " is not finite (" + std::to_string(outputs[r]) +
                    "); every row must be evaluated");
    }
}

// The estimators on the base rows `rows` (indices into 0..N-1, repeats allowed).
struct SobolEstimate {
    Eigen::VectorXd S1, ST;
    double mean = 0, variance = 0;
};

SobolEstimate estimate_sobol(const Eigen::VectorXd& fA, const Eigen::VectorXd& fB,
                             const Eigen::MatrixXd& fAB, const std::vector<int>& rows) {
    const int k = static_cast<int>(fAB.cols());
    const double N = static_cast<double>(rows.size());
    SobolEstimate e;
    double sum = 0;
    for (int j : rows) sum += fA[j] + fB[j];
    e.mean = sum / (2 * N);
    double squares = 0;
    for (int j : rows) {
        squares += (fA[j] - e.mean) * (fA[j] - e.mean) + (fB[j] - e.mean) * (fB[j] - e.mean);
    }
    e.variance = squares / (2 * N - 1);
    e.S1 = Eigen::VectorXd::Zero(k);
    e.ST = Eigen::VectorXd::Zero(k);
    if (!(e.variance > 0)) return e;
    for (int i = 0; i < k; ++i) {
        double Vi = 0, VTi = 0;
        for (int j : rows) {
            const double d = fAB(j, i) - fA[j];
            Vi += (fB[j] - e.mean) * d;
            VTi += d * d;
        }
        e.S1[i] = Vi / N / e.variance;
        e.ST[i] = VTi / (2 * N) / e.variance;
    }
    return e;
}

// The q-quantile of sorted values, linearly interpolated between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
    const double h = q * static_cast<double>(sorted.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    if (lo + 1 >= sorted.size()) return sorted.back();
    return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

}  // namespace

Eigen::VectorXd to_range(const Eigen::VectorXd& unit, const Eigen::VectorXd& lower,
                         const Eigen::VectorXd& upper, const std::vector<bool>& log_scale) {
    const char* where = "to_range";
    const Eigen::Index k = unit.size();
    require(lower.size() == k && upper.size() == k, where,
            "unit, lower and upper must have the same size");
    require(log_scale.empty() || static_cast<Eigen::Index>(log_scale.size()) == k, where,
            "log_scale must be empty or have one flag per parameter");
    Eigen::VectorXd x(k);
    for (Eigen::Index i = 0; i < k; ++i) {
        const std::string which = "parameter " + std::to_string(i) + ": ";
        const double u = unit[i], lo = lower[i], hi = upper[i];
        require(std::isfinite(lo) && std::isfinite(hi), where, which + "bounds must be finite");
        require(lo <= hi, where, which + "lower bound above upper");
        // Written so that NaN fails too.
        require(u >= 0 && u <= 1, where, which + "unit coordinate outside [0, 1]");
        const bool log = !log_scale.empty() && log_scale[i];
        if (log) require(lo > 0, where, which + "a log-scale range needs lower > 0");
        // Endpoints exactly, so a range's bounds are reached bitwise.
        if (u == 0) {
            x[i] = lo;
        } else if (u == 1) {
            x[i] = hi;
        } else if (log) {
            x[i] = std::clamp(lo * std::pow(hi / lo, u), lo, hi);
        } else {
            x[i] = std::clamp(lo + u * (hi - lo), lo, hi);
        }
    }
    return x;
}

long saltelli_rows(int k, int n_base) {
    require(k >= 1, "saltelli_rows", "k must be at least 1");
    require(n_base >= 2, "saltelli_rows", "n_base must be at least 2");
    return static_cast<long>(n_base) * (k + 2);
}

Eigen::MatrixXd saltelli_design(int k, int n_base, std::uint64_t seed) {
    const char* where = "saltelli_design";
    require(k >= 1, where, "k must be at least 1");
    require(n_base >= 2, where, "n_base must be at least 2");
    const long rows = saltelli_rows(k, n_base);
    require(rows <= std::numeric_limits<int>::max(), where, "n_base (k + 2) too large");

    std::mt19937_64 rng(seed);
    const std::vector<int> bases = first_primes(2 * k);
    std::vector<ScrambledRadicalInverse> coordinate;
    coordinate.reserve(bases.size());
    for (int b : bases) coordinate.emplace_back(b, rng);

    const Eigen::Index N = n_base;
    Eigen::MatrixXd design(rows, k);
    for (Eigen::Index j = 0; j < N; ++j) {
        for (int i = 0; i < k; ++i) {
            design(j, i) = coordinate[i](static_cast<std::uint64_t>(j));          // A
            design(N + j, i) = coordinate[k + i](static_cast<std::uint64_t>(j));  // B
        }
    }
    for (int i = 0; i < k; ++i) {
        auto AB_i = design.middleRows((2 + i) * N, N);
        AB_i = design.topRows(N);
        AB_i.col(i) = design.middleRows(N, N).col(i);
    }
    return design;
}

SobolIndices sobol_indices(const Eigen::VectorXd& outputs, int k, int n_base, int bootstrap,
                           std::uint64_t seed, double confidence) {
    const char* where = "sobol_indices";
    require(k >= 1, where, "k must be at least 1");
    require(n_base >= 2, where, "n_base must be at least 2");
    require(bootstrap >= 0, where, "bootstrap must be non-negative");
    require(confidence > 0 && confidence < 1, where, "confidence must lie in (0, 1)");
    const long rows = saltelli_rows(k, n_base);
    require(outputs.size() == rows, where,
            "expected n_base (k + 2) = " + std::to_string(rows) + " outputs, got " +
                std::to_string(outputs.size()));
    require_finite_outputs(outputs, where);

    const Eigen::Index N = n_base;
    const Eigen::VectorXd fA = outputs.segment(0, N);
    const Eigen::VectorXd fB = outputs.segment(N, N);
    const Eigen::MatrixXd fAB = outputs.segment(2 * N, k * N).reshaped(N, k);

    std::vector<int> all(n_base);
    std::iota(all.begin(), all.end(), 0);
    const SobolEstimate full = estimate_sobol(fA, fB, fAB, all);
    require(full.variance > 0, where, "the outputs of A and B do not vary (V = 0)");

    SobolIndices result;
    result.S1 = full.S1;
    result.ST = full.ST;
    result.mean = full.mean;
    result.variance = full.variance;

    std::vector<std::vector<double>> S1_boot(k), ST_boot(k);
    std::mt19937_64 rng(seed);
    std::vector<int> resample(n_base);
    for (int b = 0; b < bootstrap; ++b) {
        for (int& j : resample) j = static_cast<int>(uniform_below(rng, n_base));
        const SobolEstimate e = estimate_sobol(fA, fB, fAB, resample);
        // A resample drawing only rows of equal output has V = 0 and says nothing of the indices.
        if (!(e.variance > 0)) continue;
        for (int i = 0; i < k; ++i) {
            S1_boot[i].push_back(e.S1[i]);
            ST_boot[i].push_back(e.ST[i]);
        }
    }
    result.bootstrap_used = static_cast<int>(S1_boot[0].size());

    result.S1_low = result.S1_high = result.ST_low = result.ST_high =
        Eigen::VectorXd::Constant(k, kNaN);
    if (result.bootstrap_used > 0) {
        const double alpha = 1 - confidence;
        for (int i = 0; i < k; ++i) {
            std::sort(S1_boot[i].begin(), S1_boot[i].end());
            std::sort(ST_boot[i].begin(), ST_boot[i].end());
            result.S1_low[i] = quantile(S1_boot[i], alpha / 2);
            result.S1_high[i] = quantile(S1_boot[i], 1 - alpha / 2);
            result.ST_low[i] = quantile(ST_boot[i], alpha / 2);
            result.ST_high[i] = quantile(ST_boot[i], 1 - alpha / 2);
        }
    }
    return result;
}

double morris_delta(int levels) {
    require(levels >= 2, "morris_delta", "levels must be at least 2 (even levels recommended)");
    return levels / (2.0 * (levels - 1));
}

Eigen::MatrixXd morris_design(int k, int trajectories, int levels, std::uint64_t seed) {
    const char* where = "morris_design";
    require(k >= 1, where, "k must be at least 1");
    require(trajectories >= 1, where, "trajectories must be at least 1");
    require(levels >= 2, where, "levels must be at least 2 (even levels recommended)");
    require(static_cast<long>(trajectories) * (k + 1) <= std::numeric_limits<int>::max(), where,
            "trajectories (k + 1) too large");

    const int p = levels;
    // x*_i = 2 l / (2 (p - 1)) and x*_i + Delta = (2 l + p) / (2 (p - 1)) with l = 0 .. p/2 - 1,
    // the levels that keep x*_i + Delta <= 1; computed as quotients of integers, so for even p
    // they are the grid values i / (p - 1) bitwise.
    const int base_levels = p / 2;
    const double denominator = 2.0 * (p - 1);

    std::mt19937_64 rng(seed);
    Eigen::MatrixXd design(static_cast<Eigen::Index>(trajectories) * (k + 1), k);
    std::vector<int> order(k);
    for (int t = 0; t < trajectories; ++t) {
        Eigen::VectorXd low(k), high(k), x(k);
        for (int i = 0; i < k; ++i) {
            const auto l = static_cast<double>(uniform_below(rng, base_levels));
            low[i] = 2 * l / denominator;
            high[i] = (2 * l + p) / denominator;
        }
        // D*: +1 starts low and steps up, -1 starts high and steps down.
        for (int i = 0; i < k; ++i) x[i] = uniform_below(rng, 2) == 0 ? low[i] : high[i];
        // P*: the order in which the coordinates move.
        std::iota(order.begin(), order.end(), 0);
        shuffle(order, rng);

        const Eigen::Index first = static_cast<Eigen::Index>(t) * (k + 1);
        design.row(first) = x.transpose();
        for (int step = 0; step < k; ++step) {
            const int i = order[step];
            x[i] = x[i] == low[i] ? high[i] : low[i];
            design.row(first + 1 + step) = x.transpose();
        }
    }
    return design;
}

MorrisIndices morris_indices(const Eigen::MatrixXd& design, const Eigen::VectorXd& outputs, int k,
                             int trajectories) {
    const char* where = "morris_indices";
    require(k >= 1, where, "k must be at least 1");
    require(trajectories >= 1, where, "trajectories must be at least 1");
    const long rows = static_cast<long>(trajectories) * (k + 1);
    require(design.rows() == rows && design.cols() == k, where,
            "the design must have trajectories (k + 1) = " + std::to_string(rows) +
                " rows and k columns");
    require(outputs.size() == rows, where,
            "expected trajectories (k + 1) = " + std::to_string(rows) + " outputs, got " +
                std::to_string(outputs.size()));
    require(design.allFinite(), where, "the design is not finite");
    require_finite_outputs(outputs, where);

    MorrisIndices result;
    result.effects.resize(trajectories, k);
    std::vector<bool> moved(k);
    for (int t = 0; t < trajectories; ++t) {
        std::fill(moved.begin(), moved.end(), false);
        const Eigen::Index first = static_cast<Eigen::Index>(t) * (k + 1);
        for (int step = 0; step < k; ++step) {
            const Eigen::Index r = first + step;
            int changed = -1;
            for (int i = 0; i < k; ++i) {
                if (design(r + 1, i) == design(r, i)) continue;
                require(changed < 0, where,
                        "rows " + std::to_string(r) + " and " + std::to_string(r + 1) +
                            " differ in more than one coordinate: not a Morris design");
                changed = i;
            }
            require(changed >= 0, where,
                    "rows " + std::to_string(r) + " and " + std::to_string(r + 1) +
                        " are equal: not a Morris design");
            require(!moved[changed], where,
                    "trajectory " + std::to_string(t) + " moves coordinate " +
                        std::to_string(changed) + " twice: not a Morris design");
            moved[changed] = true;
            const double dx = design(r + 1, changed) - design(r, changed);
            result.effects(t, changed) = (outputs[r + 1] - outputs[r]) / dx;
        }
    }

    const double R = trajectories;
    result.mu = result.effects.colwise().mean().transpose();
    result.mu_star = result.effects.cwiseAbs().colwise().mean().transpose();
    result.sigma.resize(k);
    for (int i = 0; i < k; ++i) {
        result.sigma[i] =
            trajectories < 2
                ? kNaN
                : std::sqrt((result.effects.col(i).array() - result.mu[i]).square().sum() /
                            (R - 1));
    }
    return result;
}

}  // namespace ringjump::optim
