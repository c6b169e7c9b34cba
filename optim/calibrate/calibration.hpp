// Calibration: fits model constants (and the presets' shape parameters) to measured jump
// heights with Ceres, with numeric derivatives, covariance and cross-validation.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump::optim {

// One measured jump.
struct Measurement {
    // A preset (cap, cup, peanut, dish), a shape problem file (.json), or a file of outline
    // coordinates (.csv: resampled to the fit's particles, its own stored energy). A relative
    // path is taken from the data file's folder (a shape file found only from the working
    // folder, from there).
    std::string shape;
    std::string units = "m";  // of a .csv shape's coordinates: m or mm (the column `units`)
    double stored_energy_J = 0;  // 0 for a .csv shape: its outline fixes it
    int level = 0;           // the paper's level when given as one (0 otherwise)
    double height_m = 0;     // apex of the centre of gravity
    double sigma_m = 0;      // its standard uncertainty
    std::string where;       // "file:line", for messages
};

// Without a sigma, a measurement is taken as good to 5 % of its height: the spread the paper
// reports between repeated jumps is of that order, and it weighs every row by relative error.
constexpr double kDefaultRelativeSigma = 0.05;
// Least sigma a data file may give (1 um): below it the cost overflows.
constexpr double kMinSigma_m = 1e-6;
// Most measurements a data file may hold: each is simulated 2 p + 1 times per iteration.
constexpr std::size_t kMaxMeasurements = 10000;

// Whether a measurement's shape is a file of outline coordinates (.csv).
bool is_traced(const Measurement& m);

// Reads a data file: CSV with a header naming the columns shape, level or stored_energy_J (one
// of them filled in each row, neither for an outline .csv), height_mm or height_m, optionally
// sigma_mm or sigma_m, and optionally units (m or mm, default m: an outline's coordinates, empty
// for other shapes); '#' starts a comment line. InputError naming the file, line and column for anything wrong (a
// missing column, an unknown shape, a height that is not a positive number).
std::vector<Measurement> read_measurements(const std::string& path);
// The same from the text of such a file; `where` names it in messages (with the line). Outline
// paths are taken as given (from the working folder).
std::vector<Measurement> parse_measurements(const std::string& text, const std::string& where);
// A data file and the ring it was measured on: a CSV file (read_measurements; no ring), or a
// JSON file {"description": "...", "ring": {...a ring section...}, "measurements": [{"shape":
// "dish", "level": 3, "height_mm": 1180, "sigma_mm": 25}, ...]}, each measurement's keys the
// CSV's columns under the same rules; a shape file named by a relative path is taken from the
// data file's folder.
struct MeasuredData {
    std::vector<Measurement> measurements;
    RingDescription ring;  // empty for a CSV file
};
MeasuredData read_data_file(const std::string& path);
// The paper's 12 measured heights (Table I, experiment), sigma by the default rule.
std::vector<Measurement> paper_measurements();

// What can be fitted, by name: the constants (constant_names() of model.hpp) and SHAPE.width
// (the width of every dent of a bumps preset or shape file named in the data).

// The model being fitted: the constants and the shapes, each adjustable by name. The shapes
// keep every validity rule but the yield strain: a measured ring existed as measured.
// An outline the data name, and its ring as resampled for the setup's model (once: the fitted
// constants do not move particles; a model of another edge length resamples again).
struct TracedShape {
    Outline outline;
    Points position;
    double edge_length_m = 0;  // of the model `position` was made for
};

struct ModelSetup {
    PhysicalConstants constants;
    std::map<std::string, ShapeProblem> shapes;  // every preset and shape problem the data name
    std::map<std::string, TracedShape> traced;   // every outline (.csv) the data name
    int particles = 64;
    RunOptions run;
};
ModelSetup make_setup(const std::vector<Measurement>& data, int particles, std::optional<double> dt_s);
double parameter_value(const ModelSetup& setup, const std::string& name);
void set_parameter(ModelSetup& setup, const std::string& name, double value);  // InputError

// Simulated apex height of each measurement (OpenMP across rows; the same numbers on any thread
// count). A row whose shape cannot be built or whose run goes unstable gets no value.
std::vector<std::optional<double>> simulate_heights(const ModelSetup& setup,
                                                    const std::vector<Measurement>& data);

// A Gaussian prior on ln p: one extra residual (ln p - ln centre) / width in the fit.
struct Prior {
    double width = 1;              // standard deviation of ln p (1: a factor e)
    std::optional<double> centre;  // in the parameter's units; none: its start value
};

struct CalibrationSettings {
    // The bending damper and the dent width of each preset: the heights determine these (see the
    // identifiability table in results/calibration.md). The ground damper is left out: the
    // heights hardly depend on it, so a fit of it runs to its bound and never converges; fit it
    // with --params, best with a prior. k_bend stays at the strip's measured flexural rigidity.
    std::vector<std::string> parameters = {"b_bend", "cap.width", "cup.width", "peanut.width",
                                           "dish.width"};
    std::map<std::string, Prior> priors;  // by parameter name; each must be in `parameters`
    std::string loss = "none";  // none, huber, cauchy, soft_l1 (scale: one sigma)
    // Central differences in log space, h = ln(1 + relative_step): the simulator's apex moves in
    // small jumps as contact events cross step boundaries at dt = 1e-5 s, so the step must be
    // large enough that the change it measures dwarfs them (see the scan in
    // results/calibration.md).
    double relative_step = 0.05;
    double bound_factor = 20;  // each parameter within [start / f, start * f] (widths: sqrt f)
    int max_iterations = 40;
    bool progress = false;     // a line per iteration on stderr
};

// A direction in ln p is determined when its singular value is at least this fraction of the
// largest (below it the Jacobian is numerically rank deficient)...
constexpr double kDeterminedRelativeSingularValue = 1e-3;
// ...and the data fix it to better than this standard deviation of the combination (1: a factor e).
constexpr double kDeterminedLogStdDev = 1.0;
// A fitted ln p this close to its bound is on the bound.
constexpr double kAtBoundLog = 1e-6;

// One right singular vector of the weighted Jacobian d r / d ln p (free parameters only).
struct Direction {
    double singular_value = 0;
    double relative = 0;           // to the largest singular value
    double log_std_dev = 0;        // of the combination, from the data alone: 1 / singular value
    std::vector<double> vector;    // unit, over Identifiability::names; largest component positive
    std::string combination;       // e.g. "0.71 ln b_bend + 0.70 ln dish.width"
    bool determined = false;
};

// What the data determine, from the singular values of the weighted Jacobian in ln p.
struct Identifiability {
    std::vector<std::string> names;     // the free parameters, the Jacobian's columns
    std::vector<Direction> directions;  // largest singular value first
    int determined = 0;                 // how many directions are
    bool ok = false;                    // false when the Jacobian could not be evaluated
};
// The same analysis of a weighted Jacobian (rows: residuals, columns: ln p of `names`).
Identifiability identifiability_of(const Eigen::MatrixXd& jacobian, const std::vector<std::string>& names);

// The default set for these data: CalibrationSettings' default less the widths of the presets
// the data do not name (nothing could fit them).
std::vector<std::string> default_parameters(const std::vector<Measurement>& data);

struct Fit {
    std::vector<std::string> names;
    std::vector<double> start, values;
    std::vector<bool> free;             // false: held (a width whose shape no fitted row uses)
    std::vector<double> log_std_dev;    // of ln(value): its relative standard deviation
    Eigen::MatrixXd log_covariance;     // of ln p, in `names` order; zeros for held parameters
    Eigen::MatrixXd correlation;
    bool covariance_ok = false;
    std::string covariance_note;        // rank deficiency, when there is one
    // "lower", "upper" or "" per parameter: one that ends on a bound has no meaningful std dev.
    std::vector<std::string> at_bound;
    std::map<std::string, Prior> priors;  // those used, each with its centre filled in
    Identifiability identifiability;    // at the fitted values, of the data residuals alone
    std::vector<double> simulated_m;    // per measurement, at the fitted values
    double rms_relative_error = 0, max_relative_error = 0;
    // chi2: sum of squared data residuals (sigma units) over the fitted rows; chi2_prior: of the
    // prior residuals; dof: fitted rows - free parameters (chi2_per_dof NaN when dof <= 0).
    double chi2 = 0, chi2_prior = 0, chi2_per_dof = 0;
    int dof = 0;
    double initial_cost = 0, final_cost = 0;
    std::vector<double> cost_history;   // Ceres' cost (1/2 sum of squared residuals) per iteration
    int iterations = 0;
    std::string termination;            // Ceres' message
    std::string termination_type;       // CONVERGENCE, NO_CONVERGENCE, USER_SUCCESS, ...
    std::string summary;                // Ceres' brief report
};

// Fits the data; rows in `held_out` are left out of the fit (their simulated_m is still the
// prediction at the fitted values, and the errors are over the rows fitted). Parameters of
// shapes no fitted row uses stay fixed. Throws InputError for unknown names or bad settings.
Fit calibrate(const ModelSetup& start, const std::vector<Measurement>& data,
              const CalibrationSettings& settings, const std::vector<int>& held_out = {});

// The identifiability of `parameters` at the values in `setup` (the start of a fit), over every
// row of `data`, with the settings' differentiation step: shows which parameter set the data can
// determine before fitting it. Throws InputError for unknown names, UnstableError when a row
// cannot be simulated there.
Identifiability identifiability(const ModelSetup& setup, const std::vector<Measurement>& data,
                                const std::vector<std::string>& parameters,
                                const CalibrationSettings& settings);

struct CrossValidation {
    std::vector<double> leave_one_out_m;    // each row predicted by a fit without it
    std::vector<double> leave_shape_out_m;  // each row predicted by a fit without its shape
    double rms_relative_error = 0, max_relative_error = 0;             // leave one out
    double shape_rms_relative_error = 0, shape_max_relative_error = 0;  // leave one shape out
};
// Refits from the full fit's values (fewer iterations needed). Leaving a shape out, its own
// parameters (its width) go back to their start values: a new shape comes with its nominal
// dimensions, not with ones fitted to its own heights.
CrossValidation cross_validate(const ModelSetup& start, const Fit& fit,
                               const std::vector<Measurement>& data,
                               const CalibrationSettings& settings);

// The derivative of each residual-weighted cost gradient component, g_i = sum_j r_j dr_j/dln p_i,
// by central differences over a range of relative steps: where it levels off, the step is
// large enough to rise above the simulator's noise and small enough to stay local.
struct StepScanRow {
    std::string parameter;
    double relative_step = 0;
    double gradient = 0;
};
std::vector<StepScanRow> step_scan(const ModelSetup& setup, const std::vector<Measurement>& data,
                                   const std::vector<std::string>& parameters,
                                   const std::vector<double>& relative_steps);

// The fit as a constants file (`calibrate --save`): every constant at its fitted (or start)
// value, the fitted dent widths, and the posterior over the free parameters not on a bound
// (Gaussian in ln p, the fit's covariance); `fit` records the data, settings and quality.
ConstantsFile fit_constants_file(const ModelSetup& start, const Fit& fit,
                                 const std::vector<Measurement>& data, const std::string& data_name);

// The fitted setup: `start` with the fit's values set.
ModelSetup apply(const ModelSetup& start, const Fit& fit);

}  // namespace ringjump::optim
