// The module's predict() and calibrate(): the posterior's spread of an apex, and the fit of the
// constants to measured heights, as `ringjump predict` and `ringjump calibrate`.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/optim/calibrate/calibration.hpp>
#include <ringjump/optim/calibrate/posterior.hpp>
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>

#include "bindings.hpp"
#include "convert.hpp"
#include "job.hpp"

namespace ringjump::python {

namespace {

const char* const predict_doc = R"(Runs `ringjump predict`: the apex of a shape (a preset or a shape file, at a level or energy;
a .csv with resample, units, smooth as simulate())
over `samples` draws of the posterior in the constants file `constants` (calibrate --save), seeded:
the same numbers on any thread count. Returns nominal_m (at the fitted values), mean_m, std_m,
q05_m, q50_m, q95_m, quantile_m (with quantile=Q), failed, first_failure, apex_m (each draw's,
failed ones left out), has_posterior.)";

const char* const calibrate_doc = R"(Runs `ringjump calibrate`: fits params (default b_bend and the widths of the presets the data name; b_ground
only by name, best with a prior) to
measured heights. data: None (the paper's Table I), a CSV file, or columns: a dict of equal-length
sequences (or a pandas DataFrame, or anything with .items() of columns) named as the CSV's
header: shape, level or stored_energy_J, height_mm or height_m, and optionally sigma_mm or
sigma_m (None or NaN for an empty cell). Keywords as the command line's options: loss,
relative_step, max_iterations, particles, dt, threads, cross_validate; priors: {name: width} as
--prior, a Gaussian prior on ln name about its start value with that standard deviation. Returns
fitted, std_dev, simulated_m, rms_relative_error, max_relative_error, cv_* (with
cross_validate=True), at_bound ({name: 'lower', 'upper' or None}), chi2, chi2_prior, dof,
chi2_per_dof (None when dof <= 0), termination_type (Ceres': CONVERGENCE, NO_CONVERGENCE, ...),
summary. save: a path, as --save: the fit as a constants file for constants= elsewhere. A JSON
data file ({"ring": {...}, "measurements": [{...}, ...]}) carries the ring it was measured on;
ring= (a preset, a ring file or a dict, as simulate()'s) is over it.)";

py::dict prediction_dict(const optim::Prediction& p, const ConstantsFile& file) {
    py::dict d;
    d["nominal_m"] = p.nominal_m;
    d["mean_m"] = p.mean_m;
    d["std_m"] = p.std_m;
    d["q05_m"] = p.q05_m;
    d["q50_m"] = p.q50_m;
    d["q95_m"] = p.q95_m;
    if (p.quantile_m) d["quantile_m"] = *p.quantile_m;
    d["failed"] = p.failed;
    d["first_failure"] = p.first_failure.empty() ? py::object(py::none()) : py::object(py::str(p.first_failure));
    d["apex_m"] = p.apex_m;
    d["has_posterior"] = file.posterior.has_value();
    return d;
}

py::dict predict(const py::object& shape, std::optional<int> level, std::optional<double> energy,
                 std::optional<int> particles, const std::string& constants, int samples, long seed,
                 std::optional<double> quantile, std::optional<double> dt, int threads, bool resample,
                 const std::string& units, std::optional<double> smooth) {
    if (!py::isinstance<py::str>(shape)) throw InputError("shape: expected a name or a shape file");
    require_threads(threads);
    if (seed < 0) throw InputError("seed: must not be negative");
    SceneRequest request = scene_request(level, energy, particles, OutlineKeywords{resample, units, smooth});
    request.shape = shape.cast<std::string>();
    const ConstantsFile file = read_constants_file(constants);
    optim::PredictSettings settings;
    settings.samples = samples;
    settings.seed = static_cast<std::uint64_t>(seed);
    settings.quantile = quantile;
    settings.run.dt_s = dt;
    optim::Prediction p;
    {
        py::gil_scoped_release release;
        const ThreadCount scope(threads);
        p = unstable_as_runtime_error([&] { return optim::predict(request, file, settings); });
    }
    return prediction_dict(p, file);
}

// calibrate()'s data= (None: the paper's; a file; columns) and the ring they were measured on,
// under ring=.
struct Measured {
    std::vector<optim::Measurement> rows;
    RingDescription ring;
};

Measured read_measured(const py::object& data, const py::object& ring_value) {
    Measured m;
    if (data.is_none()) m.rows = optim::paper_measurements();
    else if (py::isinstance<py::str>(data)) {
        optim::MeasuredData measured = optim::read_data_file(data.cast<std::string>());
        m.rows = std::move(measured.measurements);
        m.ring = measured.ring;
    } else m.rows = optim::parse_measurements(columns_as_csv(data), "data (as a CSV: line 1 the header, line 2 row 0)");
    if (!ring_value.is_none()) m.ring = ring_over(m.ring, ring_argument(ring_value));
    return m;
}

py::dict fit_dict(const optim::Fit& fit, const std::optional<optim::CrossValidation>& cv) {
    py::dict d;
    py::dict fitted, deviation, at_bound;
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        fitted[py::str(fit.names[i])] = fit.values[i];
        deviation[py::str(fit.names[i])] = fit.values[i] * fit.log_std_dev[i];
        at_bound[py::str(fit.names[i])] = fit.at_bound[i].empty() ? py::none() : py::cast(fit.at_bound[i]);
    }
    d["fitted"] = fitted;
    d["std_dev"] = deviation;
    d["simulated_m"] = fit.simulated_m;
    d["rms_relative_error"] = fit.rms_relative_error;
    d["max_relative_error"] = fit.max_relative_error;
    d["cv_rms_relative_error"] = cv ? py::cast(cv->rms_relative_error) : py::none();
    d["cv_max_relative_error"] = cv ? py::cast(cv->max_relative_error) : py::none();
    d["at_bound"] = at_bound;
    d["chi2"] = fit.chi2;
    d["chi2_prior"] = fit.chi2_prior;
    d["dof"] = fit.dof;
    d["chi2_per_dof"] = fit.dof > 0 ? py::cast(fit.chi2_per_dof) : py::none();
    d["termination_type"] = fit.termination_type;
    d["summary"] = fit.summary;
    return d;
}

// save=: the fit as a constants file, checked by reading it back before it is written.
void save_fit(const std::string& path, const optim::ModelSetup& setup, const optim::Fit& fit,
              const std::vector<optim::Measurement>& rows, const py::object& data) {
    const std::string name = data.is_none() ? "the paper's 12 measured heights (Table I)"
                             : py::isinstance<py::str>(data) ? data.cast<std::string>()
                                                             : "columns from Python";
    const std::string text = constants_file_json(optim::fit_constants_file(setup, fit, rows, name)).dump(2) + "\n";
    (void)parse_constants_file(nlohmann::json::parse(text), path);
    write_file_atomically(path, text);
}

py::dict calibrate(const py::object& data, const std::optional<std::vector<std::string>>& params,
                   const std::string& loss, bool cross_validate, double relative_step, int max_iterations,
                   int particles, std::optional<double> dt, int threads, const std::map<std::string, double>& priors,
                   const std::optional<std::string>& save, const py::object& ring_value) {
    const Measured measured = read_measured(data, ring_value);
    const std::vector<optim::Measurement>& rows = measured.rows;
    optim::CalibrationSettings settings;
    settings.parameters = params ? *params : optim::default_parameters(rows);
    for (const auto& [name, width] : priors) settings.priors[name].width = width;
    settings.loss = loss;
    settings.relative_step = relative_step;
    settings.max_iterations = max_iterations;
    if (particles < 8 || particles > kMaxParticles)
        throw InputError("particles " + std::to_string(particles) + ": must be from 8 to " +
                         std::to_string(kMaxParticles));
    if (dt && !(*dt > 0 && *dt <= 1e-3)) throw InputError("dt: must be in (0, 1e-3] s");
    require_threads(threads);
    optim::ModelSetup setup = optim::make_setup(rows, particles, dt);
    if (!measured.ring.empty()) setup.constants = apply_ring(measured.ring, setup.constants, "the ring");
    if (save) prepare_output_file(*save, "save");
    optim::Fit fit;
    std::optional<optim::CrossValidation> cv;
    {
        py::gil_scoped_release release;
        const ThreadCount scope(threads);
        fit = optim::calibrate(setup, rows, settings);
        if (cross_validate) cv = optim::cross_validate(setup, fit, rows, settings);
    }
    py::dict d = fit_dict(fit, cv);
    if (save) save_fit(*save, setup, fit, rows, data);
    return d;
}

}  // namespace

void bind_calibrate(py::module_& m) {
    m.def("predict", &predict, py::arg("shape"), py::kw_only(), py::arg("level") = py::none(),
          py::arg("energy") = py::none(), py::arg("particles") = py::none(), py::arg("constants"),
          py::arg("samples") = 200, py::arg("seed") = 1, py::arg("quantile") = py::none(),
          py::arg("dt") = py::none(), py::arg("threads") = 0, py::arg("resample") = false,
          py::arg("units") = "m", py::arg("smooth") = py::none(), predict_doc);
    m.def("calibrate", &calibrate, py::arg("data") = py::none(), py::arg("params") = py::none(),
          py::arg("loss") = "none", py::arg("cross_validate") = false, py::arg("relative_step") = 0.05,
          py::arg("max_iterations") = 40, py::arg("particles") = 64, py::arg("dt") = py::none(),
          py::arg("threads") = 0, py::arg("priors") = std::map<std::string, double>{},
          py::arg("save") = py::none(), py::arg("ring") = py::none(), calibrate_doc);
}

}  // namespace ringjump::python
