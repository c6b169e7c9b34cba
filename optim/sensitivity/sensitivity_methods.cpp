#include <ringjump/optim/sensitivity/sensitivity_methods.hpp>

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

// The outputs of a Saltelli design, taken apart by block: fA[j], fB[j], fAB(j, i), fBA(j, i).
struct SaltelliOutputs {
    Eigen::VectorXd fA, fB;
    Eigen::MatrixXd fAB, fBA;  // N x k; fBA empty without second order
};

// The estimators on the base rows `rows` (indices into 0..N-1, repeats allowed).
struct SobolEstimate {
    Eigen::VectorXd S1, ST;
    Eigen::MatrixXd S2;  // upper triangle only; empty without second order
    double mean = 0, variance = 0;
};

SobolEstimate estimate_sobol(const SaltelliOutputs& f, const std::vector<int>& rows) {
    const int k = static_cast<int>(f.fAB.cols());
    const bool second_order = f.fBA.size() > 0;
    const double N = static_cast<double>(rows.size());
    SobolEstimate e;
    double sum = 0;
    for (int j : rows) sum += f.fA[j] + f.fB[j];
    e.mean = sum / (2 * N);
    const double m = e.mean;
    double squares = 0;
    for (int j : rows) squares += (f.fA[j] - m) * (f.fA[j] - m) + (f.fB[j] - m) * (f.fB[j] - m);
    e.variance = squares / (2 * N - 1);
    e.S1 = Eigen::VectorXd::Zero(k);
    e.ST = Eigen::VectorXd::Zero(k);
    if (second_order) e.S2 = Eigen::MatrixXd::Constant(k, k, kNaN);
    if (!(e.variance > 0)) return e;
    for (int i = 0; i < k; ++i) {
        double Vi = 0, VTi = 0;
        for (int j : rows) {
            const double d = f.fAB(j, i) - f.fA[j];
            Vi += (f.fB[j] - m) * d;
            VTi += d * d;
        }
        e.S1[i] = Vi / N / e.variance;
        e.ST[i] = VTi / (2 * N) / e.variance;
    }
    if (!second_order) return e;
    // Closed index of (i, l): BA_i and AB_l share columns i and l (from A) and differ in all
    // others, so mean g(BA_i) g(AB_l) - g(A) g(B) estimates V_i + V_l + V_il.
    for (int i = 0; i < k; ++i) {
        for (int l = i + 1; l < k; ++l) {
            double Vil = 0;
            for (int j : rows)
                Vil += (f.fBA(j, i) - m) * (f.fAB(j, l) - m) - (f.fA[j] - m) * (f.fB[j] - m);
            e.S2(i, l) = Vil / N / e.variance - e.S1[i] - e.S1[l];
        }
    }
    return e;
}

// The sample standard deviation (divisor n - 1), as numpy's std(ddof=1); NaN for n < 2.
double standard_deviation(const std::vector<double>& v) {
    if (v.size() < 2) return kNaN;
    const double n = static_cast<double>(v.size());
    double mean = 0;
    for (double x : v) mean += x / n;
    double squares = 0;
    for (double x : v) squares += (x - mean) * (x - mean);
    return std::sqrt(squares / (n - 1));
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

long saltelli_rows(int k, int n_base, bool second_order) {
    require(k >= 1, "saltelli_rows", "k must be at least 1");
    require(n_base >= 2, "saltelli_rows", "n_base must be at least 2");
    return static_cast<long>(n_base) * (second_order ? 2 * k + 2 : k + 2);
}

Eigen::MatrixXd saltelli_design(int k, int n_base, std::uint64_t seed, bool second_order) {
    const char* where = "saltelli_design";
    require(k >= 1, where, "k must be at least 1");
    require(n_base >= 2, where, "n_base must be at least 2");
    const long rows = saltelli_rows(k, n_base, second_order);
    require(rows <= std::numeric_limits<int>::max(), where, "n_base (2k + 2) too large");

    std::mt19937_64 rng(seed);
    const std::vector<int> bases = first_primes(2 * k);
    std::vector<ScrambledRadicalInverse> coordinate;
    coordinate.reserve(bases.size());
    for (int b : bases) coordinate.emplace_back(b, rng);

    const Eigen::Index block = second_order ? 2 * k + 2 : k + 2;
    Eigen::MatrixXd design(rows, k);
    Eigen::RowVectorXd A(k), B(k);
    for (Eigen::Index j = 0; j < n_base; ++j) {
        for (int i = 0; i < k; ++i) {
            A[i] = coordinate[i](static_cast<std::uint64_t>(j));
            B[i] = coordinate[k + i](static_cast<std::uint64_t>(j));
        }
        const Eigen::Index first = j * block;
        design.row(first) = A;
        for (int i = 0; i < k; ++i) {
            design.row(first + 1 + i) = A;  // AB^(i)
            design(first + 1 + i, i) = B[i];
            if (second_order) {
                design.row(first + 1 + k + i) = B;  // BA^(i)
                design(first + 1 + k + i, i) = A[i];
            }
        }
        design.row(first + block - 1) = B;
    }
    return design;
}

SobolIndices sobol_indices(const Eigen::VectorXd& outputs, int k, int n_base, int bootstrap,
                           std::uint64_t seed, double confidence, bool second_order) {
    const char* where = "sobol_indices";
    require(k >= 1, where, "k must be at least 1");
    require(n_base >= 2, where, "n_base must be at least 2");
    require(bootstrap >= 0, where, "bootstrap must be non-negative");
    require(confidence > 0 && confidence < 1, where, "confidence must lie in (0, 1)");
    const long rows = saltelli_rows(k, n_base, second_order);
    require(outputs.size() == rows, where,
            std::string("expected n_base ") + (second_order ? "(2k + 2)" : "(k + 2)") + " = " +
                std::to_string(rows) + " outputs, got " + std::to_string(outputs.size()));
    require_finite_outputs(outputs, where);

    // Take the blocks apart (SALib's separate_output_values).
    const Eigen::Index N = n_base, block = second_order ? 2 * k + 2 : k + 2;
    SaltelliOutputs f;
    f.fA.resize(N);
    f.fB.resize(N);
    f.fAB.resize(N, k);
    if (second_order) f.fBA.resize(N, k);
    for (Eigen::Index j = 0; j < N; ++j) {
        const Eigen::Index first = j * block;
        f.fA[j] = outputs[first];
        f.fB[j] = outputs[first + block - 1];
        for (int i = 0; i < k; ++i) {
            f.fAB(j, i) = outputs[first + 1 + i];
            if (second_order) f.fBA(j, i) = outputs[first + 1 + k + i];
        }
    }

    std::vector<int> all(n_base);
    std::iota(all.begin(), all.end(), 0);
    const SobolEstimate full = estimate_sobol(f, all);
    require(full.variance > 0, where, "the outputs of A and B do not vary (V = 0)");

    SobolIndices result;
    result.S1 = full.S1;
    result.ST = full.ST;
    result.S2 = full.S2;
    result.mean = full.mean;
    result.variance = full.variance;

    // Bootstrap estimates of each index: S1 and ST by parameter, S2 by pair (i, l), i < l.
    std::vector<std::vector<double>> S1_boot(k), ST_boot(k), S2_boot(second_order ? k * k : 0);
    std::mt19937_64 rng(seed);
    std::vector<int> resample(n_base);
    for (int b = 0; b < bootstrap; ++b) {
        for (int& j : resample) j = static_cast<int>(uniform_below(rng, n_base));
        const SobolEstimate e = estimate_sobol(f, resample);
        // A resample drawing only rows of equal output has V = 0 and says nothing of the indices.
        if (!(e.variance > 0)) continue;
        for (int i = 0; i < k; ++i) {
            S1_boot[i].push_back(e.S1[i]);
            ST_boot[i].push_back(e.ST[i]);
            if (second_order)
                for (int l = i + 1; l < k; ++l) S2_boot[i * k + l].push_back(e.S2(i, l));
        }
    }
    result.bootstrap_used = static_cast<int>(S1_boot[0].size());

    const double z = normal_quantile(0.5 + confidence / 2);
    const double alpha = 1 - confidence;
    // The half-width and the percentile interval of one index from its bootstrap estimates.
    auto interval = [&](std::vector<double>& boot, double& conf, double& low, double& high) {
        conf = z * standard_deviation(boot);
        low = high = kNaN;
        if (boot.empty()) return;
        std::sort(boot.begin(), boot.end());
        low = quantile(boot, alpha / 2);
        high = quantile(boot, 1 - alpha / 2);
    };
    result.S1_conf = result.S1_low = result.S1_high = Eigen::VectorXd::Constant(k, kNaN);
    result.ST_conf = result.ST_low = result.ST_high = Eigen::VectorXd::Constant(k, kNaN);
    for (int i = 0; i < k; ++i) {
        interval(S1_boot[i], result.S1_conf[i], result.S1_low[i], result.S1_high[i]);
        interval(ST_boot[i], result.ST_conf[i], result.ST_low[i], result.ST_high[i]);
    }
    if (second_order) {
        result.S2_conf = result.S2_low = result.S2_high = Eigen::MatrixXd::Constant(k, k, kNaN);
        for (int i = 0; i < k; ++i)
            for (int l = i + 1; l < k; ++l)
                interval(S2_boot[i * k + l], result.S2_conf(i, l), result.S2_low(i, l),
                         result.S2_high(i, l));
    }
    return result;
}

double normal_quantile(double p) {
    require(p > 0 && p < 1, "normal_quantile", "p must lie in (0, 1)");
    // Bisection on Phi(x) = erfc(-x / sqrt 2) / 2, monotone; 200 halvings of [-40, 40] reach
    // the spacing of doubles. Called once per analysis, so speed does not matter.
    double lo = -40, hi = 40;
    for (int it = 0; it < 200 && hi - lo > 0; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi) break;
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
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
                             int trajectories, int bootstrap, std::uint64_t seed,
                             double confidence) {
    const char* where = "morris_indices";
    require(k >= 1, where, "k must be at least 1");
    require(trajectories >= 1, where, "trajectories must be at least 1");
    require(bootstrap >= 0, where, "bootstrap must be non-negative");
    require(confidence > 0 && confidence < 1, where, "confidence must lie in (0, 1)");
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

    // mu_star over resamples of the trajectories, with replacement (SALib draws them the same
    // way, per parameter; here one draw serves all parameters).
    std::vector<std::vector<double>> mu_star_boot(k);
    std::mt19937_64 rng(seed);
    for (int b = 0; b < bootstrap; ++b) {
        Eigen::VectorXd sum = Eigen::VectorXd::Zero(k);
        for (int t = 0; t < trajectories; ++t)
            sum += result.effects.row(static_cast<Eigen::Index>(uniform_below(rng, trajectories)))
                       .cwiseAbs()
                       .transpose();
        for (int i = 0; i < k; ++i) mu_star_boot[i].push_back(sum[i] / R);
    }
    const double z = normal_quantile(0.5 + confidence / 2);
    result.mu_star_conf.resize(k);
    for (int i = 0; i < k; ++i) result.mu_star_conf[i] = z * standard_deviation(mu_star_boot[i]);
    return result;
}

}  // namespace ringjump::optim
