#include "calibration.hpp"

#include <ceres/ceres.h>
#include <omp.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <ringjump/batch.hpp>
#include <ringjump/csv.hpp>
#include <ringjump/errors.hpp>
#include <ringjump/input_file.hpp>
#include <ringjump/limits.hpp>
#include <ringjump/shapes.hpp>

namespace ringjump::optim {

namespace {

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(" \t\r");
    if (first == std::string::npos) return {};
    return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream in(line);
    std::string field;
    while (std::getline(in, field, ',')) fields.push_back(trim(field));
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    return fields;
}

bool is_width(const std::string& name) {
    return name.size() > 6 && name.compare(name.size() - 6, 6, ".width") == 0;
}

// One measurement simulated in one setup; nothing when the shape cannot be built there or the
// run goes unstable.
std::optional<double> simulate_row(const ModelSetup& setup, const Measurement& m) {
    try {
        const Model model = make_model(setup.constants, setup.particles);
        ShapeSpec spec = setup.shapes.at(m.shape).spec;
        spec.stored_energy_J = m.stored_energy_J;
        const ShapeResult shape = build_shape(model, spec);
        if (!shape.validity.valid()) return std::nullopt;
        const Outcome o = simulate({model, shape.position}, setup.run);
        if (o.status != RunStatus::ok) return std::nullopt;
        return o.apex_height_m;
    } catch (const InputError&) {  // constants made non-physical by a trial step
        return std::nullopt;
    }
}

// Every (setup, row) pair at once, spread over the MPI ranks and their threads; results[s][r].
std::vector<std::vector<std::optional<double>>> simulate_all(
    const std::vector<ModelSetup>& setups, const std::vector<Measurement>& rows) {
    const int count = static_cast<int>(setups.size() * rows.size());
    const std::vector<std::optional<double>> heights = batch::run<std::optional<double>>(
        count, [&](int k) { return simulate_row(setups[k / rows.size()], rows[k % rows.size()]); });
    std::vector<std::vector<std::optional<double>>> out(setups.size(),
                                                        std::vector<std::optional<double>>(rows.size()));
    for (int k = 0; k < count; ++k) out[k / rows.size()][k % rows.size()] = heights[static_cast<std::size_t>(k)];
    return out;
}

// d h / d ln p by central differences; one-sided where one side cannot be simulated (a preset
// whose dent is as sharp as the strip allows cannot be narrowed), none where neither can.
std::optional<double> log_slope(const std::optional<double>& centre, const std::optional<double>& plus,
                                const std::optional<double>& minus, double log_step) {
    if (plus && minus) return (*plus - *minus) / (2 * log_step);
    if (centre && plus) return (*plus - *centre) / log_step;
    if (centre && minus) return (*centre - *minus) / log_step;
    return std::nullopt;
}

// The parameters as Ceres sees them: x_i = ln(p_i / start_i), one block of size one each, so
// that a block can be held constant.
struct LogParameters {
    const ModelSetup& start;
    const std::vector<std::string>& names;
    std::vector<double> start_values;

    LogParameters(const ModelSetup& s, const std::vector<std::string>& n) : start(s), names(n) {
        for (const std::string& name : names) {
            const double v = parameter_value(start, name);
            if (!(v > 0))
                throw InputError("parameter " + name + " starts at " + std::to_string(v) +
                                 ": a fit in log space needs a positive start");
            start_values.push_back(v);
        }
    }
    ModelSetup at(const std::vector<double>& x) const {
        ModelSetup setup = start;
        for (std::size_t i = 0; i < names.size(); ++i)
            set_parameter(setup, names[i], start_values[i] * std::exp(x[i]));
        return setup;
    }
};

// All residuals (h_sim - h_measured) / sigma at once, with a Jacobian by central differences
// whose perturbed runs are all simulated in one parallel loop.
class HeightResiduals final : public ceres::CostFunction {
public:
    HeightResiduals(const LogParameters& parameters, const std::vector<Measurement>& rows,
                    double log_step)
        : parameters_(parameters), rows_(rows), log_step_(log_step) {
        for (std::size_t i = 0; i < parameters.names.size(); ++i) mutable_parameter_block_sizes()->push_back(1);
        set_num_residuals(static_cast<int>(rows.size()));
    }

    bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
        const std::size_t n = parameters_.names.size();
        std::vector<double> base(n);
        for (std::size_t i = 0; i < n; ++i) base[i] = x[i][0];
        std::vector<ModelSetup> setups = {parameters_.at(base)};
        std::vector<std::size_t> perturbed;
        if (jacobians)
            for (std::size_t i = 0; i < n; ++i)
                if (jacobians[i]) {
                    perturbed.push_back(i);
                    for (double sign : {+1.0, -1.0}) {
                        std::vector<double> p = base;
                        p[i] += sign * log_step_;
                        setups.push_back(parameters_.at(p));
                    }
                }
        const auto heights = simulate_all(setups, rows_);
        for (const auto& h : heights[0])
            if (!h) return false;  // Ceres shrinks its step and tries again
        for (std::size_t r = 0; r < rows_.size(); ++r)
            residuals[r] = (*heights[0][r] - rows_[r].height_m) / rows_[r].sigma_m;
        for (std::size_t k = 0; k < perturbed.size(); ++k)
            for (std::size_t r = 0; r < rows_.size(); ++r) {
                const auto slope = log_slope(heights[0][r], heights[1 + 2 * k][r],
                                             heights[2 + 2 * k][r], log_step_);
                if (!slope) return false;
                jacobians[perturbed[k]][r] = *slope / rows_[r].sigma_m;
            }
        return true;
    }

private:
    const LogParameters& parameters_;
    const std::vector<Measurement>& rows_;
    double log_step_;
};

class Progress final : public ceres::IterationCallback {
public:
    Progress(std::vector<double>& history, bool print) : history_(history), print_(print) {}
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
        if (s.iteration == 0 || s.step_is_successful) history_.push_back(s.cost);
        if (print_)
            std::fprintf(stderr, "calibrate: iteration %2d  cost %.6g  %s  |step| %.3g  radius %.3g  "
                                 "%.1f s\n",
                         s.iteration, s.cost, s.step_is_successful ? "accepted" : "rejected",
                         s.step_norm, s.trust_region_radius, s.cumulative_time_in_seconds);
        return ceres::SOLVER_CONTINUE;
    }

private:
    std::vector<double>& history_;
    bool print_;
};

ceres::LossFunction* make_loss(const std::string& name) {
    if (name == "none") return nullptr;
    if (name == "huber") return new ceres::HuberLoss(1.0);
    if (name == "cauchy") return new ceres::CauchyLoss(1.0);
    if (name == "soft_l1") return new ceres::SoftLOneLoss(1.0);
    throw InputError("unknown loss '" + name + "' (none, huber, cauchy, soft_l1)");
}

void errors_over(const std::vector<Measurement>& data, const std::vector<double>& simulated,
                 const std::vector<int>& rows, double& rms, double& largest) {
    double sum = 0;
    largest = 0;
    for (int r : rows) {
        const double e = (simulated[r] - data[r].height_m) / data[r].height_m;
        sum += e * e;
        largest = std::max(largest, std::abs(e));
    }
    rms = rows.empty() ? 0 : std::sqrt(sum / static_cast<double>(rows.size()));
}

std::vector<int> all_rows(std::size_t n) {
    std::vector<int> rows(n);
    for (std::size_t i = 0; i < n; ++i) rows[i] = static_cast<int>(i);
    return rows;
}

}  // namespace

std::vector<Measurement> read_measurements(const std::string& path) {
    return parse_measurements(read_text_file(path, "CSV"), path);
}

std::vector<Measurement> parse_measurements(const std::string& text, const std::string& path) {
    const std::vector<CsvRow> rows = parse_csv(text, path, kMaxMeasurements, "the limit of measurements");
    std::vector<std::string> header;
    std::vector<Measurement> data;
    auto where = [&](int line_number) { return path + ":" + std::to_string(line_number); };
    for (const CsvRow& row : rows) {
        if (row.comment) continue;
        std::vector<std::string> fields;
        for (const std::string& f : row.fields) fields.push_back(trim_blanks(f));
        const int number = row.line;
        if (header.empty()) {
            header = fields;
            auto has = [&](const char* c) {
                for (const std::string& h : header)
                    if (h == c) return true;
                return false;
            };
            if (!has("shape")) throw InputError(where(number) + ": the header has no column 'shape'");
            if (!has("height_mm") && !has("height_m"))
                throw InputError(where(number) + ": the header has no column 'height_mm' (or height_m)");
            if (!has("level") && !has("stored_energy_J"))
                throw InputError(where(number) + ": the header has no column 'level' or 'stored_energy_J'");
            for (std::size_t c = 0; c < header.size(); ++c) {
                const std::string& h = header[c];
                if (h != "shape" && h != "level" && h != "stored_energy_J" && h != "height_mm" &&
                    h != "height_m" && h != "sigma_mm" && h != "sigma_m")
                    throw InputError(where(number) + ": unknown column '" + h +
                                     "' (shape, level, stored_energy_J, height_mm, height_m, "
                                     "sigma_mm, sigma_m)");
                for (std::size_t d = 0; d < c; ++d)
                    if (header[d] == h) throw InputError(where(number) + ": column '" + h + "' twice");
            }
            if (has("height_mm") && has("height_m"))
                throw InputError(where(number) + ": both height_mm and height_m; give one");
            if (has("sigma_mm") && has("sigma_m"))
                throw InputError(where(number) + ": both sigma_mm and sigma_m; give one");
            continue;
        }
        if (fields.size() != header.size())
            throw InputError(where(number) + ": " + std::to_string(fields.size()) +
                             " fields, but the header has " + std::to_string(header.size()));
        Measurement m;
        m.where = where(number);
        std::optional<double> level, energy, height, sigma;
        for (std::size_t c = 0; c < header.size(); ++c) {
            const std::string& column = header[c];
            const std::string& value = fields[c];
            if (column == "shape") {
                m.shape = value;
                continue;
            }
            if (value.empty()) continue;
            const std::optional<double> number_value = parse_finite_number(value);
            if (!number_value)
                throw InputError(m.where + ": column " + column + ": '" + value + "' is not a number (or not finite)");
            if (column == "level") level = *number_value;
            else if (column == "stored_energy_J") energy = *number_value;
            else if (column == "height_mm") height = *number_value * 1e-3;
            else if (column == "height_m") height = *number_value;
            else if (column == "sigma_mm") sigma = *number_value * 1e-3;
            else if (column == "sigma_m") sigma = *number_value;
        }
        if (m.shape.empty()) throw InputError(m.where + ": no shape");
        if (!is_preset(m.shape) && !(m.shape.size() > 5 && m.shape.substr(m.shape.size() - 5) == ".json"))
            throw InputError(m.where + ": unknown shape '" + m.shape +
                             "' (cap, cup, peanut, dish, or a shape problem file .json)");
        if (level.has_value() == energy.has_value())
            throw InputError(m.where + ": give a level or a stored_energy_J (one of them)");
        if (level) {
            if (*level != 1 && *level != 2 && *level != 3)
                throw InputError(m.where + ": column level: level " + fields[std::distance(
                                     header.begin(), std::find(header.begin(), header.end(), "level"))] +
                                 ": the paper's levels are 1, 2, 3");
            m.level = static_cast<int>(*level);
            m.stored_energy_J = level_energy(m.level);
        } else {
            if (!(*energy >= kMinStoredEnergy_J && *energy <= 100))
                throw InputError(m.where + ": column stored_energy_J: must be from " +
                                 std::to_string(kMinStoredEnergy_J) + " to 100 J");
            m.stored_energy_J = *energy;
        }
        if (!height) throw InputError(m.where + ": no measured height");
        // A jump of the ring is millimetres to metres: outside 0.1 mm to 100 m a unit is wrong.
        if (!(*height > 0)) throw InputError(m.where + ": the measured height must be positive");
        if (!(*height >= 1e-4 && *height <= 100))
            throw InputError(m.where + ": the measured height must be from 0.1 mm to 100 m (a unit wrong?)");
        m.height_m = *height;
        if (sigma && !(*sigma > 0)) throw InputError(m.where + ": sigma must be positive");
        // No jump is measured to better than a micrometre, nor to worse than its own height
        // ten times over: beyond those a sigma makes the cost infinite or meaningless.
        if (sigma && !(*sigma >= kMinSigma_m && *sigma <= 10 * m.height_m))
        {
            std::ostringstream out;
            out << m.where << ": sigma " << *sigma * 1e3 << " mm must be from 1 um to ten times the height";
            throw InputError(out.str());
        }
        m.sigma_m = sigma.value_or(kDefaultRelativeSigma * m.height_m);
        data.push_back(m);
    }
    if (header.empty()) throw InputError(path + ": empty, expected a header line");
    if (data.empty()) throw InputError(path + ": no measurements");
    return data;
}

std::vector<Measurement> paper_measurements() {
    std::vector<Measurement> data;
    for (const PaperRow& row : paper_table()) {
        Measurement m;
        m.shape = row.shape;
        m.level = row.level;
        m.stored_energy_J = row.stored_energy_J;
        m.height_m = row.experiment_m;
        m.sigma_m = kDefaultRelativeSigma * m.height_m;
        m.where = "the paper's Table I (" + row.shape + ", level " + std::to_string(row.level) + ")";
        data.push_back(m);
    }
    return data;
}

ModelSetup make_setup(const std::vector<Measurement>& data, int particles, double dt_s) {
    ModelSetup setup;
    setup.particles = particles;
    setup.run.dt_s = dt_s;
    for (const Measurement& m : data)
        if (!setup.shapes.count(m.shape)) {
            try {
                setup.shapes[m.shape] = is_preset(m.shape) ? preset_problem(m.shape) : load_shape_problem(m.shape);
            } catch (const InputError& e) {
                throw InputError(m.where + ": " + e.what());
            }
            // A measured ring existed: the yield rule is a margin for designing new shapes, not a
            // reason to drop a measurement when a trial step sharpens its dent a little. (The cap
            // and cup presets sit on that limit, so with it no fit could move them.)
            setup.shapes[m.shape].spec.yield_strain = std::numeric_limits<double>::infinity();
        }
    return setup;
}

double parameter_value(const ModelSetup& setup, const std::string& name) {
    if (is_constant_name(name)) return constant_value(setup.constants, name);
    if (is_width(name)) {
        const std::string shape = name.substr(0, name.size() - 6);
        const auto it = setup.shapes.find(shape);
        if (it == setup.shapes.end())
            throw InputError("parameter " + name + ": the data name no shape '" + shape + "'");
        const CurvatureProfile& p = it->second.spec.profile;
        if (p.basis != CurvatureProfile::Basis::bumps || p.bumps.empty())
            throw InputError("parameter " + name + ": '" + shape + "' has no dents (bumps) to widen");
        return p.bumps[0].width;
    }
    std::string known;
    for (const std::string& n : constant_names()) known += n + ", ";
    throw InputError("unknown parameter '" + name + "' (" + known + "or SHAPE.width)");
}

void set_parameter(ModelSetup& setup, const std::string& name, double value) {
    if (is_constant_name(name)) {
        set_constant(setup.constants, name, value);
    } else {
        (void)parameter_value(setup, name);  // the checks and their messages
        for (CurvatureProfile::Bump& b : setup.shapes[name.substr(0, name.size() - 6)].spec.profile.bumps)
            b.width = value;
    }
}

std::vector<std::optional<double>> simulate_heights(const ModelSetup& setup,
                                                    const std::vector<Measurement>& data) {
    return simulate_all({setup}, data)[0];
}

ModelSetup apply(const ModelSetup& start, const Fit& fit) {
    ModelSetup setup = start;
    for (std::size_t i = 0; i < fit.names.size(); ++i) set_parameter(setup, fit.names[i], fit.values[i]);
    return setup;
}

Fit calibrate(const ModelSetup& start, const std::vector<Measurement>& data,
              const CalibrationSettings& settings, const std::vector<int>& held_out) {
    if (settings.parameters.empty()) throw InputError("no parameters to fit");
    if (!(settings.relative_step > 0 && settings.relative_step < 0.5))
        throw InputError("relative_step must be in (0, 0.5)");
    if (!(settings.bound_factor > 1)) throw InputError("bound_factor must be above 1");
    std::set<std::string> seen;
    for (const std::string& name : settings.parameters) {
        if (!seen.insert(name).second) throw InputError("parameter " + name + " is listed twice");
        (void)parameter_value(start, name);
    }
    std::vector<Measurement> fitted;
    std::vector<int> fitted_rows;
    for (std::size_t r = 0; r < data.size(); ++r)
        if (std::find(held_out.begin(), held_out.end(), static_cast<int>(r)) == held_out.end()) {
            fitted.push_back(data[r]);
            fitted_rows.push_back(static_cast<int>(r));
        }
    if (fitted.empty()) throw InputError("no measurements left to fit");

    const LogParameters parameters(start, settings.parameters);
    const std::size_t n = settings.parameters.size();
    std::vector<double> x(n, 0.0);
    ceres::Problem problem;
    std::vector<double*> blocks;
    for (double& xi : x) blocks.push_back(&xi);
    problem.AddResidualBlock(new HeightResiduals(parameters, fitted, std::log1p(settings.relative_step)),
                             make_loss(settings.loss), blocks);
    Fit fit;
    fit.names = settings.parameters;
    fit.start = parameters.start_values;
    for (std::size_t i = 0; i < n; ++i) {
        const std::string& name = settings.parameters[i];
        const double bound = std::log(is_width(name) ? std::sqrt(settings.bound_factor) : settings.bound_factor);
        problem.SetParameterLowerBound(blocks[i], 0, -bound);
        problem.SetParameterUpperBound(blocks[i], 0, bound);
        // A shape's width with none of its rows in the fit is not identifiable: held.
        if (is_width(name)) {
            const std::string shape = name.substr(0, name.size() - 6);
            bool used = false;
            for (const Measurement& m : fitted) used |= m.shape == shape;
            if (!used) problem.SetParameterBlockConstant(blocks[i]);
        }
    }

    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = settings.max_iterations;
    options.function_tolerance = 1e-7;
    options.parameter_tolerance = 1e-6;
    options.num_threads = 1;  // the parallelism is inside the residuals
    // A rejected step only shrinks the trust region: Ceres' projected line search would ask for
    // a Jacobian (2n + 1 simulations per row) at every trial point.
    options.max_num_line_search_step_size_iterations = 0;
    Progress progress(fit.cost_history, settings.progress);
    options.callbacks.push_back(&progress);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable())
        throw UnstableError("the fit failed: " + summary.message +
                                 " (no parameter set near the start simulates every row)");
    fit.initial_cost = summary.initial_cost;
    fit.final_cost = summary.final_cost;
    fit.iterations = static_cast<int>(summary.iterations.size()) - 1;
    fit.termination = summary.message;
    fit.summary = summary.BriefReport();
    for (std::size_t i = 0; i < n; ++i) fit.values.push_back(parameters.start_values[i] * std::exp(x[i]));

    // Covariance of the log parameters, by SVD so a rank-deficient Jacobian still gives the
    // well-determined directions; the rank itself is reported from the Jacobian's singular
    // values.
    std::vector<const double*> free_blocks;
    std::vector<int> free_index;
    for (std::size_t i = 0; i < n; ++i)
        if (!problem.IsParameterBlockConstant(blocks[i])) {
            free_blocks.push_back(blocks[i]);
            free_index.push_back(static_cast<int>(i));
        }
    fit.log_std_dev.assign(n, 0.0);
    fit.correlation = Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    ceres::CRSMatrix crs;
    ceres::Problem::EvaluateOptions evaluate;
    evaluate.parameter_blocks.assign(blocks.begin(), blocks.end());
    double cost = 0;
    if (problem.Evaluate(evaluate, &cost, nullptr, nullptr, &crs)) {
        Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
        for (int r = 0; r < crs.num_rows; ++r)
            for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) jacobian(r, crs.cols[k]) = crs.values[k];
        Eigen::MatrixXd free_jacobian(jacobian.rows(), static_cast<Eigen::Index>(free_index.size()));
        for (std::size_t k = 0; k < free_index.size(); ++k) free_jacobian.col(static_cast<Eigen::Index>(k)) = jacobian.col(free_index[k]);
        const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(free_jacobian).singularValues();
        const double ratio = s.size() ? s.minCoeff() / s.maxCoeff() : 1;
        int rank = 0;
        for (Eigen::Index k = 0; k < s.size(); ++k) rank += s(k) > 1e-7 * s(0);
        std::ostringstream note;
        note << "Jacobian rank " << rank << " of " << free_index.size()
             << "; smallest/largest singular value " << ratio;
        fit.covariance_note = note.str();
    }
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;  // drop directions the data do not determine
    covariance_options.min_reciprocal_condition_number = 1e-12;
    ceres::Covariance covariance(covariance_options);
    if (!free_blocks.empty() && covariance.Compute(free_blocks, &problem)) {
        const int m = static_cast<int>(free_blocks.size());
        Eigen::MatrixXd c(m, m);
        for (int a = 0; a < m; ++a)
            for (int b = 0; b < m; ++b) covariance.GetCovarianceBlock(free_blocks[a], free_blocks[b], &c(a, b));
        for (int a = 0; a < m; ++a) fit.log_std_dev[free_index[a]] = std::sqrt(std::max(c(a, a), 0.0));
        for (int a = 0; a < m; ++a)
            for (int b = 0; b < m; ++b) {
                const double d = std::sqrt(c(a, a) * c(b, b));
                fit.correlation(free_index[a], free_index[b]) = d > 0 ? c(a, b) / d : (a == b);
            }
        fit.covariance_ok = true;
    }

    const auto heights = simulate_heights(apply(start, fit), data);
    for (std::size_t r = 0; r < data.size(); ++r) {
        if (!heights[r]) throw UnstableError(data[r].where + ": cannot be simulated at the fitted values");
        fit.simulated_m.push_back(*heights[r]);
    }
    errors_over(data, fit.simulated_m, fitted_rows, fit.rms_relative_error, fit.max_relative_error);
    return fit;
}

CrossValidation cross_validate(const ModelSetup& start, const Fit& fit,
                               const std::vector<Measurement>& data,
                               const CalibrationSettings& settings) {
    const ModelSetup fitted = apply(start, fit);
    CrossValidation cv;
    cv.leave_one_out_m.resize(data.size());
    cv.leave_shape_out_m.resize(data.size());
    CalibrationSettings quiet = settings;
    quiet.progress = false;
    for (std::size_t r = 0; r < data.size(); ++r) {
        if (settings.progress) std::fprintf(stderr, "calibrate: cross-validation, leaving out %s\n", data[r].where.c_str());
        cv.leave_one_out_m[r] = calibrate(fitted, data, quiet, {static_cast<int>(r)}).simulated_m[r];
    }
    std::vector<std::string> shapes;
    for (const Measurement& m : data)
        if (std::find(shapes.begin(), shapes.end(), m.shape) == shapes.end()) shapes.push_back(m.shape);
    for (const std::string& shape : shapes) {
        std::vector<int> held;
        for (std::size_t r = 0; r < data.size(); ++r)
            if (data[r].shape == shape) held.push_back(static_cast<int>(r));
        if (held.size() == data.size()) break;  // one shape only: nothing to learn from
        if (settings.progress) std::fprintf(stderr, "calibrate: cross-validation, leaving out shape %s\n", shape.c_str());
        ModelSetup without = fitted;
        const std::string own = shape + ".width";
        for (const std::string& name : settings.parameters)
            if (name == own) set_parameter(without, name, parameter_value(start, name));
        const Fit f = calibrate(without, data, quiet, held);
        for (int r : held) cv.leave_shape_out_m[r] = f.simulated_m[r];
    }
    const std::vector<int> rows = all_rows(data.size());
    errors_over(data, cv.leave_one_out_m, rows, cv.rms_relative_error, cv.max_relative_error);
    errors_over(data, cv.leave_shape_out_m, rows, cv.shape_rms_relative_error, cv.shape_max_relative_error);
    return cv;
}

std::vector<StepScanRow> step_scan(const ModelSetup& setup, const std::vector<Measurement>& data,
                                   const std::vector<std::string>& parameters,
                                   const std::vector<double>& relative_steps) {
    std::vector<ModelSetup> setups = {setup};
    for (const std::string& name : parameters)
        for (double step : relative_steps)
            for (double sign : {+1.0, -1.0}) {
                ModelSetup s = setup;
                set_parameter(s, name, parameter_value(setup, name) * std::exp(sign * std::log1p(step)));
                setups.push_back(s);
            }
    const auto heights = simulate_all(setups, data);
    std::vector<StepScanRow> rows;
    std::size_t k = 1;
    for (const std::string& name : parameters)
        for (double step : relative_steps) {
            double gradient = 0;
            for (std::size_t r = 0; r < data.size(); ++r) {
                const auto slope = log_slope(heights[0][r], heights[k][r], heights[k + 1][r],
                                             std::log1p(step));
                if (!heights[0][r] || !slope)
                    throw UnstableError(data[r].where + ": cannot be simulated in the step scan");
                const double residual = (*heights[0][r] - data[r].height_m) / data[r].sigma_m;
                gradient += residual * *slope / data[r].sigma_m;
            }
            rows.push_back({name, step, gradient});
            k += 2;
        }
    return rows;
}

}  // namespace ringjump::optim
