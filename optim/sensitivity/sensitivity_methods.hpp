// Global sensitivity analysis (Sobol indices by the Saltelli scheme, Morris elementary effects)
// in SALib's layout and names, with the sample design separated from the analysis so that
// evaluations can be sharded.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace ringjump::optim {

// Everything below works in the unit hypercube [0,1]^k: a design is a matrix whose rows are points
// of the cube, the caller maps each row to physical parameters (to_range), evaluates the model at
// any subset of rows, anywhere, and hands the outputs back in row order. A design depends only on
// its arguments (k, size, seed), bitwise, on any platform (the generator is std::mt19937_64, whose
// output the standard fixes, and no std::*_distribution is used). No function here runs threads.
// Bad arguments throw std::invalid_argument.

// Maps a point of the unit cube to parameters: lower + u (upper - lower), or, where log_scale[i],
// lower (upper / lower)^u (geometric interpolation; needs lower > 0). u = 0 and u = 1 map exactly
// to the bounds. log_scale may be empty (all linear). Needs lower <= upper, finite, and u in [0,1].
Eigen::VectorXd to_range(const Eigen::VectorXd& unit, const Eigen::VectorXd& lower,
                         const Eigen::VectorXd& upper, const std::vector<bool>& log_scale = {});

// ---- Sobol indices ----------------------------------------------------------------------------

// Rows of the Saltelli design in SALib's layout (SALib.sample.saltelli), N = n_base base samples
// j = 0 .. N-1, each a block of consecutive rows:
//   A_j, AB_j^(0), .., AB_j^(k-1), [BA_j^(0), .., BA_j^(k-1),] B_j
// with AB^(i) = A with column i taken from B and BA^(i) = B with column i taken from A; the BA rows
// only when second_order (SALib's calc_second_order, default true there and here). So a block
// has 2k + 2 rows, or k + 2 without second order, and a file of these rows can be analysed by
// SALib's sobol.analyze as well as by sobol_indices (saltelli_rows counts them).
// A and B are the first and last k coordinates of a 2k-dimensional randomised Halton sequence
// (Owen's random digit permutations: an independent random permutation of the digits 0..b-1 at
// every digit position of every coordinate), points 0 .. N-1. Each row is then uniform on the
// cube, so the estimators' numerators stay unbiased, while the sample fills the cube more evenly
// than independent uniforms (the errors at N = 2048 on the Ishigami function are a third of plain
// Monte Carlo's); the permutations also break up the striped projections plain Halton shows in
// its high bases. The permutations depend only on (k, seed), so A and B for a larger n_base begin
// with A and B for a smaller one. Coordinates lie in [0, 1).
Eigen::MatrixXd saltelli_design(int k, int n_base, std::uint64_t seed, bool second_order = true);

// n_base (2k + 2), or n_base (k + 2) without second order: the rows of saltelli_design.
long saltelli_rows(int k, int n_base, bool second_order = true);

struct SobolIndices {
    // SALib's names. *_conf: half-widths of a normal interval, z sd(bootstrap estimates) with z
    // the normal quantile at 0.5 + confidence / 2 (as SALib's sobol.analyze); *_low, *_high:
    // the percentile interval of the same bootstrap estimates, which needs no normality.
    Eigen::VectorXd S1, S1_conf, S1_low, S1_high;  // first-order indices
    Eigen::VectorXd ST, ST_conf, ST_low, ST_high;  // total-effect indices
    // Second-order indices S2(i, l), i < l, k x k; NaN on and below the diagonal, as SALib leaves
    // them. Empty (0 x 0) without second order.
    Eigen::MatrixXd S2, S2_conf, S2_low, S2_high;
    double variance = 0;  // V, of the pooled f(A), f(B) (2N values, divisor 2N - 1)
    double mean = 0;      // of the pooled f(A), f(B)
    int bootstrap_used = 0;  // resamples behind the intervals (those with V = 0 are dropped)
};

// Sobol indices from the outputs f at the rows of saltelli_design(k, n_base, seed, second_order),
// in row order (the design itself is not needed, so the outputs of SALib's sampler's rows serve
// as well). With V the variance of the pooled f(A), f(B), m their mean and g = f - m:
//   S1_i    = 1/N sum_j g(B)_j (g(AB_i)_j - g(A)_j) / V                    (Saltelli et al. 2010)
//   ST_i    = 1/(2N) sum_j (g(A)_j - g(AB_i)_j)^2 / V                      (Jansen 1999)
//   S2_il   = 1/N sum_j (g(BA_i)_j g(AB_l)_j - g(A)_j g(B)_j) / V - S1_i - S1_l  (Saltelli 2002)
// SALib computes the same on outputs standardised to mean 0 (its variance has divisor 2N).
// Centring by m leaves the estimators consistent and removes terms such as m mean(f(AB_i) -
// f(A)), zero on average but with a spread that grows with m^2 (a jump height's mean is large
// next to its variation). No estimator is confined to [0, 1]: small negative values are noise.
// Intervals: bootstrap, `bootstrap` resamples (seeded by `seed`) of the N base rows j with
// replacement, each re-estimating V, m and all indices; `confidence` their coverage.
// The bootstrap treats the base rows as independent, so for the quasi-random design the intervals
// are those of plain Monte Carlo, conservative (the actual error is usually smaller). With
// bootstrap = 0 the intervals are NaN (and the *_conf with fewer than 2 resamples). Throws if
// outputs are not finite or all equal (V = 0).
SobolIndices sobol_indices(const Eigen::VectorXd& outputs, int k, int n_base, int bootstrap = 200,
                           std::uint64_t seed = 1, double confidence = 0.95,
                           bool second_order = true);

// The quantile of the standard normal distribution at p in (0, 1) (z = 1.95996 at 0.975).
double normal_quantile(double p);

// ---- Morris elementary effects ----------------------------------------------------------------

// The step of a p-level Morris grid, in unit coordinates: p / (2 (p - 1)).
double morris_delta(int levels);

// Rows of the Morris design: `trajectories` blocks of k + 1 rows, each block one trajectory of
// Morris's (1991) construction on the p-level grid {0, 1/(p-1), .., 1}: a random base point x*
// with coordinates in {0, 1/(p-1), .., 1 - Delta}, random directions D* (each coordinate starts at
// x*_i and steps up by Delta, or starts at x*_i + Delta and steps down), and a random order P* in
// which the coordinates move, one per row. For even p every point lies on the grid (recommended);
// for odd p the moved coordinates x*_i + Delta fall between grid levels. Needs levels >= 2.
Eigen::MatrixXd morris_design(int k, int trajectories, int levels, std::uint64_t seed);

struct MorrisIndices {
    Eigen::VectorXd mu;       // mean elementary effect
    Eigen::VectorXd mu_star;  // mean absolute elementary effect (Campolongo et al. 2007)
    Eigen::VectorXd sigma;    // standard deviation of the effects (divisor r - 1; NaN for r = 1)
    // Half-width of mu_star's interval, as SALib's morris.analyze: z sd of mu_star over bootstrap
    // resamples of the trajectories (NaN with fewer than 2 resamples).
    Eigen::VectorXd mu_star_conf;
    Eigen::MatrixXd effects;  // the elementary effects, trajectories x k
};

// Elementary effects EE_i = (f(x + e_i dx) - f(x)) / dx from the outputs at the rows of `design`
// (a morris_design, in row order), dx the signed change of coordinate i as read from the design,
// so the effects are per unit of the unit cube (of the parameter's whole range). Throws unless
// every step of every trajectory moves exactly one coordinate and each coordinate once.
// mu_star_conf: `bootstrap` resamples of the trajectories (seeded by `seed`), at `confidence`.
MorrisIndices morris_indices(const Eigen::MatrixXd& design, const Eigen::VectorXd& outputs, int k,
                             int trajectories, int bootstrap = 100, std::uint64_t seed = 1,
                             double confidence = 0.95);

}  // namespace ringjump::optim
