#include <ringjump/optim/calibrate/calibration.hpp>

#include <ceres/ceres.h>
#include <omp.h>

#include <Eigen/SVD>
#include <algorithm>
#include <filesystem>
#include <cmath>
#include <exception>
#include <limits>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/input_file.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/model/version.hpp>
#include <ringjump/sim/io/shape_files.hpp>

namespace ringjump::optim {

namespace {

bool is_width(const std::string& name) {
    return name.size() > 6 && name.compare(name.size() - 6, 6, ".width") == 0;
}

// One measurement simulated in one setup; nothing when the shape cannot be built there or the
// run goes unstable.
std::optional<double> simulate_row(const ModelSetup& setup, const Measurement& m) {
    try {
        const Model model = make_model(setup.constants, setup.particles);
        if (is_traced(m)) {
            const TracedShape& traced = setup.traced.at(m.shape);
            const Outcome o = simulate(
                {model, traced.edge_length_m == model.edge_length_m
                            ? traced.position
                            : ring_from_outline(model, traced.outline, std::nullopt, m.shape).position},
                setup.run);
            if (o.status != RunStatus::ok) return std::nullopt;
            return o.apex_height_m;
        }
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

// A Gaussian prior on ln p in the fit's coordinates x = ln(p / start):
// (x - ln(centre / start)) / width.
struct PriorResidual {
    double centre_log;
    double width;
    template <typename T>
    bool operator()(const T* x, T* residual) const {
        residual[0] = (x[0] - centre_log) / width;
        return true;
    }
    static ceres::CostFunction* Create(double centre_log, double width) {
        return new ceres::AutoDiffCostFunction<PriorResidual, 1, 1>(new PriorResidual{centre_log, width});
    }
};

// The settings' priors checked, each with its centre filled in (the start value by default).
std::map<std::string, Prior> checked_priors(const ModelSetup& start, const CalibrationSettings& settings) {
    std::map<std::string, Prior> priors;
    for (const auto& [name, prior] : settings.priors) {
        if (std::find(settings.parameters.begin(), settings.parameters.end(), name) == settings.parameters.end())
            throw InputError("prior on " + name + ": not a fitted parameter (add it to the parameters)");
        if (!(prior.width > 0 && std::isfinite(prior.width)))
            throw InputError("prior on " + name + ": its width (the std dev of ln " + name +
                             ") must be a positive number");
        if (prior.centre && !(*prior.centre > 0 && std::isfinite(*prior.centre)))
            throw InputError("prior on " + name + ": its centre must be positive (a prior in ln p)");
        Prior filled = prior;
        if (!filled.centre) filled.centre = parameter_value(start, name);
        priors[name] = filled;
    }
    return priors;
}

Eigen::MatrixXd dense(const ceres::CRSMatrix& crs) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r)
        for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) m(r, crs.cols[k]) = crs.values[k];
    return m;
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

bool is_traced(const Measurement& m) {
    return m.shape.size() > 4 && m.shape.compare(m.shape.size() - 4, 4, ".csv") == 0;
}

namespace {

// The columns of a data file (a CSV header's, a JSON measurement's keys), in the order they
// are read.
constexpr const char* kColumns[] = {"shape", "level", "stored_energy_J", "height_mm", "height_m",
                                    "sigma_mm", "sigma_m", "units"};

bool is_column(const std::string& name) {
    for (const char* c : kColumns)
        if (name == c) return true;
    return false;
}

std::string column_list() {
    std::string list;
    for (const char* c : kColumns) list += (list.empty() ? "" : ", ") + std::string(c);
    return list;
}

// A height (or a sigma) in two units is refused, not one of them kept: the CSV's header and a
// JSON measurement's keys alike.
void refuse_two_units(const std::vector<std::string>& columns, const std::string& where) {
    auto has = [&](const char* c) { return std::find(columns.begin(), columns.end(), c) != columns.end(); };
    if (has("height_mm") && has("height_m")) throw InputError(where + ": both height_mm and height_m; give one");
    if (has("sigma_mm") && has("sigma_m")) throw InputError(where + ": both sigma_mm and sigma_m; give one");
}

// An outline named by a relative path sits beside the data file; so does a shape file, unless
// it is only found from the working folder (as these were once read).
void place_beside(Measurement& m, const std::filesystem::path& folder) {
    if (is_preset(m.shape) || !std::filesystem::path(m.shape).is_relative()) return;
    const std::string beside = (folder / m.shape).lexically_normal().string();
    std::error_code error;
    if (is_traced(m) || std::filesystem::exists(beside, error) || !std::filesystem::exists(m.shape, error))
        m.shape = beside;
}

}  // namespace

std::vector<Measurement> read_measurements(const std::string& path) {
    std::vector<Measurement> data = parse_measurements(read_text_file(path, "CSV"), path);
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    for (Measurement& m : data) place_beside(m, folder);
    return data;
}

namespace {

// One measurement from its cells (each column's text, as a CSV row has them), `where` naming it
// in messages.
Measurement measurement_from(const std::vector<std::string>& header, const std::vector<std::string>& fields,
                             const std::string& where) {
    Measurement m;
    m.where = where;
    std::optional<double> level, energy, height, sigma;
    std::string units;
    for (std::size_t c = 0; c < header.size(); ++c) {
        const std::string& column = header[c];
        const std::string& value = fields[c];
        if (column == "shape") {
            m.shape = value;
            continue;
        }
        if (column == "units") {
            units = value;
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
    if (!is_preset(m.shape) && !is_traced(m) &&
        !(m.shape.size() > 5 && m.shape.substr(m.shape.size() - 5) == ".json"))
        throw InputError(m.where + ": unknown shape '" + m.shape +
                         "' (cap, cup, peanut, dish, a shape problem file .json or an outline .csv)");
    if (!units.empty() && !is_traced(m))
        throw InputError(m.where + ": column units: '" + units +
                         "' is for an outline's coordinates (.csv); leave it empty for " + m.shape);
    if (is_traced(m)) {
        if (level || energy)
            throw InputError(m.where + ": an outline (" + m.shape +
                             ") fixes its own stored energy; leave level and stored_energy_J empty");
        m.units = units.empty() ? "m" : units;
        (void)metres_per_unit(m.units, m.where + ": column units");
    } else if (level.has_value() == energy.has_value())
        throw InputError(m.where + ": give a level or a stored_energy_J (one of them)");
    if (is_traced(m)) {
    } else if (level) {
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
    return m;
}

}  // namespace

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
                if (!is_column(h))
                    throw InputError(where(number) + ": unknown column '" + h + "' (" + column_list() + ")");
                for (std::size_t d = 0; d < c; ++d)
                    if (header[d] == h) throw InputError(where(number) + ": column '" + h + "' twice");
            }
            refuse_two_units(header, where(number));
            continue;
        }
        if (fields.size() != header.size())
            throw InputError(where(number) + ": " + std::to_string(fields.size()) +
                             " fields, but the header has " + std::to_string(header.size()));
        data.push_back(measurement_from(header, fields, where(number)));
    }
    if (header.empty()) throw InputError(path + ": empty, expected a header line");
    if (data.empty()) throw InputError(path + ": no measurements");
    return data;
}

MeasuredData read_data_file(const std::string& path) {
    const bool json = path.size() > 5 && path.compare(path.size() - 5, 5, ".json") == 0;
    if (!json) return {read_measurements(path), {}};
    const nlohmann::json document = read_json_file(path);
    const JsonReader read{path};
    refuse_ring_keys_at_top(document, path);
    read.only_keys(document, "(top)", {"description", "ring", "measurements"});
    MeasuredData data;
    if (document.contains("ring")) data.ring = parse_ring(document.at("ring"), path);
    const nlohmann::json& list = read.array(read.member(document, "(top)", "measurements"), "measurements");
    if (list.empty()) read.fail("measurements", "no measurements");
    if (list.size() > kMaxMeasurements)
        read.fail("measurements", std::to_string(list.size()) + " measurements, above the limit of " +
                                      std::to_string(kMaxMeasurements));
    // Each measurement an object with the CSV's columns as keys, checked by the same rules.
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string item = "measurements[" + std::to_string(i) + "]";
        const nlohmann::json& object = list[i];
        read.object(object, item);
        for (const auto& [key, value] : object.items())
            if (key != "description" && !is_column(key))
                read.fail(item + "." + key, "unknown key (known here: " + column_list() + ", description)");
        std::vector<std::string> header, fields;
        for (const std::string column : kColumns) {
            if (!object.contains(column)) continue;
            header.push_back(column);
            const nlohmann::json& value = object.at(column);
            const std::string at = item + "." + column;
            if (column == "shape" || column == "units") fields.push_back(read.text(value, at));
            else {
                (void)read.number(value, at);  // a finite number, or an error naming the key
                fields.push_back(value.dump());
            }
        }
        if (object.contains("description")) (void)read.text(object.at("description"), item + ".description");
        refuse_two_units(header, path + ": " + item);
        Measurement m = measurement_from(header, fields, path + ": " + item);
        place_beside(m, folder);
        data.measurements.push_back(m);
    }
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

ModelSetup make_setup(const std::vector<Measurement>& data, int particles, std::optional<double> dt_s) {
    ModelSetup setup;
    std::map<std::string, std::string> units_of;  // each outline's units, as first given
    setup.particles = particles;
    setup.run.dt_s = dt_s;
    for (const Measurement& m : data) {
        if (is_traced(m)) {
            const auto known = setup.traced.find(m.shape);
            if (known == setup.traced.end()) {
                try {
                    TracedShape& traced = setup.traced[m.shape];
                    traced.outline = read_outline_csv(m.shape, m.units);
                    const Model model = make_model(setup.constants, particles);
                    traced.position = ring_from_outline(model, traced.outline, std::nullopt, m.shape).position;
                    traced.edge_length_m = model.edge_length_m;
                } catch (const InputError& e) {
                    throw InputError(m.where + ": " + e.what());
                }
                units_of[m.shape] = m.units;
            } else if (units_of[m.shape] != m.units) {
                throw InputError(m.where + ": " + m.shape + " in " + m.units + ", but in " +
                                 units_of[m.shape] + " on an earlier row");
            }
            continue;
        }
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

std::vector<std::string> default_parameters(const std::vector<Measurement>& data) {
    std::vector<std::string> names;
    for (const std::string& name : CalibrationSettings{}.parameters) {
        // Not a structured binding: clang before 16 cannot capture one in a lambda.
        const std::pair<std::string, bool> width = width_parameter(name);
        const bool named = std::any_of(data.begin(), data.end(),
                                       [&](const Measurement& m) { return m.shape == width.first; });
        if (!width.second || named) names.push_back(name);
    }
    return names;
}

ConstantsFile fit_constants_file(const ModelSetup& start, const Fit& fit,
                                 const std::vector<Measurement>& data, const std::string& data_name) {
    const ModelSetup fitted = apply(start, fit);
    ConstantsFile file;
    file.made_by = "ringjump calibrate --save (" + provenance() + ")";
    for (const std::string& name : constant_names()) file.constants[name] = constant_value(fitted.constants, name);
    // The ring the data were measured on, when it is not the paper's; its rigidity is k_bend's.
    if (!is_paper_ring(fitted.constants)) {
        file.ring = ring_of(fitted.constants);
        file.ring.flexural_rigidity_Nm2.reset();
    }
    std::vector<int> posterior_index;
    std::vector<std::string> left_out;
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        const auto [shape, is_width] = width_parameter(fit.names[i]);
        if (is_width && fit.free[i]) file.shape_widths[shape] = fit.values[i];
        // A held parameter was not fitted; one on a bound has no meaningful spread.
        if (fit.free[i] && fit.at_bound[i].empty() && fit.covariance_ok) posterior_index.push_back(static_cast<int>(i));
        else left_out.push_back(fit.names[i]);
    }
    if (!posterior_index.empty()) {
        Posterior posterior;
        const auto n = static_cast<Eigen::Index>(posterior_index.size());
        posterior.covariance_log.resize(n, n);
        for (Eigen::Index a = 0; a < n; ++a) {
            posterior.parameters.push_back(fit.names[static_cast<std::size_t>(posterior_index[a])]);
            for (Eigen::Index b = 0; b < n; ++b)
                posterior.covariance_log(a, b) = fit.log_covariance(posterior_index[a], posterior_index[b]);
        }
        // Symmetric to the last bit, as the reader requires.
        posterior.covariance_log = 0.5 * (posterior.covariance_log + posterior.covariance_log.transpose()).eval();
        file.posterior = std::move(posterior);
    }
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t r = 0; r < data.size(); ++r)
        rows.push_back({{"shape", data[r].shape},
                        {"level", data[r].level > 0 ? nlohmann::json(data[r].level) : nlohmann::json(nullptr)},
                        {"stored_energy_J", is_traced(data[r]) ? nlohmann::json(nullptr)
                                                               : nlohmann::json(data[r].stored_energy_J)},
                        {"measured_m", data[r].height_m},
                        {"sigma_m", data[r].sigma_m},
                        {"fitted_m", fit.simulated_m[r]}});
    file.fit = {{"data", data_name},
                {"particles", start.particles},
                {"dt_s", start.run.dt_s ? nlohmann::json(*start.run.dt_s) : nlohmann::json(nullptr)},
                {"parameters", fit.names},
                {"values", fit.values},
                {"at_bound", fit.at_bound},
                {"left_out_of_posterior", left_out},
                {"termination_type", fit.termination_type},
                {"chi2", fit.chi2},
                {"dof", fit.dof},
                {"chi2_per_dof", std::isfinite(fit.chi2_per_dof) ? nlohmann::json(fit.chi2_per_dof) : nlohmann::json(nullptr)},
                {"rms_relative_error", fit.rms_relative_error},
                {"rows", rows}};
    return file;
}

ModelSetup apply(const ModelSetup& start, const Fit& fit) {
    ModelSetup setup = start;
    for (std::size_t i = 0; i < fit.names.size(); ++i) set_parameter(setup, fit.names[i], fit.values[i]);
    return setup;
}

Identifiability identifiability_of(const Eigen::MatrixXd& jacobian, const std::vector<std::string>& names) {
    Identifiability out;
    out.names = names;
    out.ok = true;
    const Eigen::Index n = jacobian.cols();
    if (n == 0) return out;
    // Full V: with fewer rows than parameters the directions beyond the rows are null ones.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian, Eigen::ComputeFullV);
    const Eigen::VectorXd& s = svd.singularValues();
    const double largest = s.size() ? s(0) : 0;
    for (Eigen::Index k = 0; k < n; ++k) {
        Direction d;
        d.singular_value = k < s.size() ? s(k) : 0;
        d.relative = largest > 0 ? d.singular_value / largest : 0;
        // The combination v . ln p has variance 1 / s^2 (sigma-weighted residuals).
        d.log_std_dev = d.singular_value > 0 ? 1 / d.singular_value : std::numeric_limits<double>::infinity();
        Eigen::VectorXd v = svd.matrixV().col(k);
        // Largest component first, as printed (two decimals; ties in the parameters' order).
        const auto printed = [&](Eigen::Index i) { return std::lround(std::abs(v(i)) * 100); };
        std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
        for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
        std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return printed(a) > printed(b); });
        const Eigen::Index biggest = order[0];
        if (v(biggest) < 0) v = -v;  // a sign convention, so that runs compare
        d.vector.assign(v.data(), v.data() + v.size());
        for (Eigen::Index i : order) {
            // Components under 0.1 carry under 1 % of the direction's squared length.
            if (i != biggest && std::abs(v(i)) < 0.1) continue;
            char term[160];
            std::snprintf(term, sizeof term, "%s%.2f ln %s", d.combination.empty() ? "" : v(i) < 0 ? " - " : " + ",
                          d.combination.empty() ? v(i) : std::abs(v(i)), names[static_cast<std::size_t>(i)].c_str());
            d.combination += term;
        }
        d.determined = d.relative >= kDeterminedRelativeSingularValue && d.log_std_dev < kDeterminedLogStdDev;
        out.determined += d.determined;
        out.directions.push_back(d);
    }
    return out;
}

Identifiability identifiability(const ModelSetup& setup, const std::vector<Measurement>& data,
                                const std::vector<std::string>& parameters,
                                const CalibrationSettings& settings) {
    if (parameters.empty()) throw InputError("no parameters to study");
    if (data.empty()) throw InputError("no measurements to study the parameters with");
    if (!(settings.relative_step > 0 && settings.relative_step < 0.5))
        throw InputError("relative_step must be in (0, 0.5)");
    std::set<std::string> seen;
    for (const std::string& name : parameters) {
        if (!seen.insert(name).second) throw InputError("parameter " + name + " is listed twice");
        (void)parameter_value(setup, name);
    }
    const LogParameters at(setup, parameters);
    const HeightResiduals residuals(at, data, std::log1p(settings.relative_step));
    const std::size_t n = parameters.size();
    std::vector<double> x(n, 0.0), r(data.size());
    std::vector<const double*> blocks;
    for (const double& xi : x) blocks.push_back(&xi);
    std::vector<std::vector<double>> columns(n, std::vector<double>(data.size()));
    std::vector<double*> jacobians;
    for (auto& c : columns) jacobians.push_back(c.data());
    if (!residuals.Evaluate(blocks.data(), r.data(), jacobians.data()))
        throw UnstableError("identifiability: a row cannot be simulated at the start values or a step "
                            "from them (" + std::to_string(settings.relative_step) + " relative)");
    Eigen::MatrixXd jacobian(static_cast<Eigen::Index>(data.size()), static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t row = 0; row < data.size(); ++row)
            jacobian(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(i)) = columns[i][row];
    return identifiability_of(jacobian, parameters);
}

namespace {

void check_settings(const ModelSetup& start, const CalibrationSettings& settings) {
    if (settings.parameters.empty()) throw InputError("no parameters to fit");
    if (!(settings.relative_step > 0 && settings.relative_step < 0.5))
        throw InputError("relative_step must be in (0, 0.5)");
    if (!(settings.bound_factor > 1)) throw InputError("bound_factor must be above 1");
    std::set<std::string> seen;
    for (const std::string& name : settings.parameters) {
        if (!seen.insert(name).second) throw InputError("parameter " + name + " is listed twice");
        (void)parameter_value(start, name);
    }
}

// The rows the fit uses (all but the held-out ones) and their indices in the data.
struct FittedRows {
    std::vector<Measurement> rows;
    std::vector<int> index;
};

FittedRows rows_to_fit(const std::vector<Measurement>& data, const std::vector<int>& held_out) {
    FittedRows fitted;
    for (std::size_t r = 0; r < data.size(); ++r)
        if (std::find(held_out.begin(), held_out.end(), static_cast<int>(r)) == held_out.end()) {
            fitted.rows.push_back(data[r]);
            fitted.index.push_back(static_cast<int>(r));
        }
    if (fitted.rows.empty()) throw InputError("no measurements left to fit");
    return fitted;
}

// The least-squares problem in the log parameters x (ln p / p_start): the heights' residuals,
// a residual per prior, the bounds.
struct CalibrationProblem {
    std::vector<double> x;
    std::vector<double*> blocks;
    ceres::Problem problem;
    ceres::ResidualBlockId data_block = nullptr;
    std::vector<double> prior_centre_log, prior_width, bound;
};

void build_problem(const LogParameters& parameters, const FittedRows& fitted,
                   const CalibrationSettings& settings, const std::map<std::string, Prior>& priors,
                   CalibrationProblem& p) {
    const std::size_t n = settings.parameters.size();
    p.x.assign(n, 0.0);
    for (double& xi : p.x) p.blocks.push_back(&xi);
    p.data_block = p.problem.AddResidualBlock(
        new HeightResiduals(parameters, fitted.rows, std::log1p(settings.relative_step)),
        make_loss(settings.loss), p.blocks);
    // A prior is one more residual on its parameter's block, in the same problem (no loss: it is
    // a belief, not a measurement that may be an outlier).
    p.prior_centre_log.assign(n, 0.0);
    p.prior_width.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto it = priors.find(settings.parameters[i]);
        if (it == priors.end()) continue;
        p.prior_centre_log[i] = std::log(*it->second.centre / parameters.start_values[i]);
        p.prior_width[i] = it->second.width;
        p.problem.AddResidualBlock(PriorResidual::Create(p.prior_centre_log[i], p.prior_width[i]),
                                   nullptr, p.blocks[i]);
    }
    p.bound.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::string& name = settings.parameters[i];
        p.bound[i] = std::log(is_width(name) ? std::sqrt(settings.bound_factor) : settings.bound_factor);
        p.problem.SetParameterLowerBound(p.blocks[i], 0, -p.bound[i]);
        p.problem.SetParameterUpperBound(p.blocks[i], 0, p.bound[i]);
        // A shape's width with none of its rows in the fit is not identifiable: held.
        if (is_width(name)) {
            const std::string shape = name.substr(0, name.size() - 6);
            bool used = false;
            for (const Measurement& m : fitted.rows) used |= m.shape == shape;
            if (!used) p.problem.SetParameterBlockConstant(p.blocks[i]);
        }
    }
}

void solve(const CalibrationSettings& settings, const LogParameters& parameters,
           CalibrationProblem& p, Fit& fit) {
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = settings.max_iterations;
    // The tolerances match the simulator's resolution: the apex moves in small jumps as contact
    // events cross step boundaries (the step scan in results/calibration.md), so the cost is
    // rough at the level of 1e-3 of itself, and a step far shorter than the differentiation
    // step (0.05 in ln p) is below what the central differences resolve. Tighter, the fit spends
    // its last iterations on rejected steps in that roughness, for changes far below the
    // parameters' standard deviations (README, `ringjump calibrate`).
    options.function_tolerance = 1e-3;
    options.parameter_tolerance = 1e-3;
    options.num_threads = 1;  // the parallelism is inside the residuals
    // A rejected step only shrinks the trust region: Ceres' projected line search would ask for
    // a Jacobian (2n + 1 simulations per row) at every trial point.
    options.max_num_line_search_step_size_iterations = 0;
    Progress progress(fit.cost_history, settings.progress);
    options.callbacks.push_back(&progress);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &p.problem, &summary);
    if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable())
        throw UnstableError("the fit failed: " + summary.message +
                                 " (no parameter set near the start simulates every row)");
    fit.initial_cost = summary.initial_cost;
    fit.final_cost = summary.final_cost;
    fit.iterations = static_cast<int>(summary.iterations.size()) - 1;
    fit.termination = summary.message;
    fit.termination_type = ceres::TerminationTypeToString(summary.termination_type);
    fit.summary = summary.BriefReport();
    for (std::size_t i = 0; i < p.x.size(); ++i)
        fit.values.push_back(parameters.start_values[i] * std::exp(p.x[i]));
}

// Which parameters were free, and which ended on a bound.
std::vector<int> note_free_parameters(const CalibrationProblem& p, Fit& fit) {
    const std::size_t n = p.x.size();
    std::vector<int> free_index;
    fit.free.assign(n, false);
    fit.at_bound.assign(n, "");
    for (std::size_t i = 0; i < n; ++i) {
        fit.free[i] = !p.problem.IsParameterBlockConstant(p.blocks[i]);
        if (!fit.free[i]) continue;
        free_index.push_back(static_cast<int>(i));
        if (p.x[i] <= -p.bound[i] + kAtBoundLog) fit.at_bound[i] = "lower";
        if (p.x[i] >= p.bound[i] - kAtBoundLog) fit.at_bound[i] = "upper";
    }
    return free_index;
}

// What the heights determine: the data residuals' Jacobian alone, without the loss, its rank
// and the identifiability of the free parameters.
void note_identifiability(CalibrationProblem& p, const CalibrationSettings& settings,
                          const std::vector<int>& free_index, Fit& fit) {
    ceres::CRSMatrix crs;
    ceres::Problem::EvaluateOptions evaluate;
    evaluate.parameter_blocks.assign(p.blocks.begin(), p.blocks.end());
    evaluate.residual_blocks = {p.data_block};
    evaluate.apply_loss_function = false;
    double cost = 0;
    if (!p.problem.Evaluate(evaluate, &cost, nullptr, nullptr, &crs)) return;
    const Eigen::MatrixXd jacobian = dense(crs);
    Eigen::MatrixXd free_jacobian(jacobian.rows(), static_cast<Eigen::Index>(free_index.size()));
    std::vector<std::string> free_names;
    for (std::size_t k = 0; k < free_index.size(); ++k) {
        free_jacobian.col(static_cast<Eigen::Index>(k)) = jacobian.col(free_index[k]);
        free_names.push_back(settings.parameters[static_cast<std::size_t>(free_index[k])]);
    }
    fit.identifiability = identifiability_of(free_jacobian, free_names);
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(free_jacobian).singularValues();
    const double ratio = s.size() ? s.minCoeff() / s.maxCoeff() : 1;
    int rank = 0;
    for (Eigen::Index k = 0; k < s.size(); ++k) rank += s(k) > 1e-7 * s(0);
    std::ostringstream note;
    note << "Jacobian rank " << rank << " of " << free_index.size()
         << "; smallest/largest singular value " << ratio;
    fit.covariance_note = note.str();
}

// Covariance of the log parameters, by SVD so a rank-deficient Jacobian still gives the
// well-determined directions.
void estimate_covariance(CalibrationProblem& p, const std::vector<int>& free_index, Fit& fit) {
    const auto N = static_cast<Eigen::Index>(p.x.size());
    fit.log_std_dev.assign(p.x.size(), 0.0);
    fit.log_covariance = Eigen::MatrixXd::Zero(N, N);
    fit.correlation = Eigen::MatrixXd::Identity(N, N);
    std::vector<const double*> free_blocks;
    for (int i : free_index) free_blocks.push_back(p.blocks[static_cast<std::size_t>(i)]);
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;  // drop directions the data do not determine
    covariance_options.min_reciprocal_condition_number = 1e-12;
    ceres::Covariance covariance(covariance_options);
    if (free_blocks.empty() || !covariance.Compute(free_blocks, &p.problem)) return;
    const int m = static_cast<int>(free_blocks.size());
    Eigen::MatrixXd c(m, m);
    for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) covariance.GetCovarianceBlock(free_blocks[a], free_blocks[b], &c(a, b));
    for (int a = 0; a < m; ++a) fit.log_std_dev[free_index[a]] = std::sqrt(std::max(c(a, a), 0.0));
    for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) fit.log_covariance(free_index[a], free_index[b]) = c(a, b);
    for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) {
            const double d = std::sqrt(c(a, a) * c(b, b));
            fit.correlation(free_index[a], free_index[b]) = d > 0 ? c(a, b) / d : (a == b);
        }
    fit.covariance_ok = true;
}

// Every row simulated at the fitted values, the errors and chi2 of the fitted rows.
void score(const ModelSetup& start, const std::vector<Measurement>& data, const FittedRows& fitted,
           const CalibrationProblem& p, std::size_t free_count, Fit& fit) {
    const auto heights = simulate_heights(apply(start, fit), data);
    for (std::size_t r = 0; r < data.size(); ++r) {
        if (!heights[r]) throw UnstableError(data[r].where + ": cannot be simulated at the fitted values");
        fit.simulated_m.push_back(*heights[r]);
    }
    errors_over(data, fit.simulated_m, fitted.index, fit.rms_relative_error, fit.max_relative_error);
    for (std::size_t k = 0; k < fitted.rows.size(); ++k) {
        const double residual =
            (fit.simulated_m[static_cast<std::size_t>(fitted.index[k])] - fitted.rows[k].height_m) /
            fitted.rows[k].sigma_m;
        fit.chi2 += residual * residual;
    }
    for (std::size_t i = 0; i < p.x.size(); ++i)
        if (p.prior_width[i] > 0)
            fit.chi2_prior += std::pow((p.x[i] - p.prior_centre_log[i]) / p.prior_width[i], 2);
    fit.dof = static_cast<int>(fitted.index.size()) - static_cast<int>(free_count);
    fit.chi2_per_dof = fit.dof > 0 ? fit.chi2 / fit.dof : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Fit calibrate(const ModelSetup& start, const std::vector<Measurement>& data,
              const CalibrationSettings& settings, const std::vector<int>& held_out) {
    check_settings(start, settings);
    const FittedRows fitted = rows_to_fit(data, held_out);
    const std::map<std::string, Prior> priors = checked_priors(start, settings);
    const LogParameters parameters(start, settings.parameters);
    Fit fit;
    fit.names = settings.parameters;
    fit.start = parameters.start_values;
    fit.priors = priors;
    CalibrationProblem problem;
    build_problem(parameters, fitted, settings, priors, problem);
    solve(settings, parameters, problem, fit);
    const std::vector<int> free_index = note_free_parameters(problem, fit);
    note_identifiability(problem, settings, free_index, fit);
    estimate_covariance(problem, free_index, fit);
    score(start, data, fitted, problem, free_index.size(), fit);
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
    // The refits start from the fitted values; a prior stays about the original start.
    quiet.priors = checked_priors(start, settings);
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
