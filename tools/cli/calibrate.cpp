// `ringjump calibrate`: fits model constants (and the presets' dent widths) to measured jump
// heights, with uncertainties, cross-validation and, with --results, results/calibration.md.

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <sstream>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/optim/calibrate/calibration.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

using Json = nlohmann::ordered_json;
using namespace ringjump::optim;

std::vector<std::string> split_names(const std::string& list) {
    std::vector<std::string> names;
    std::stringstream in(list);
    std::string name;
    while (std::getline(in, name, ','))
        if (!name.empty()) names.push_back(name);
    return names;
}

// --prior NAME=WIDTH,...: a Gaussian prior on ln NAME about its start value, WIDTH its std dev.
std::map<std::string, Prior> parse_priors(const std::string& list) {
    std::map<std::string, Prior> priors;
    for (const std::string& item : split_names(list)) {
        const auto eq = item.find('=');
        const std::string name = item.substr(0, eq);
        const std::string width = eq == std::string::npos ? "" : item.substr(eq + 1);
        const std::string bad = "--prior '" + item + "': expected NAME=WIDTH, WIDTH the standard deviation of ln NAME";
        if (name.empty() || width.empty()) throw InputError(bad);
        std::size_t used = 0;
        double value = 0;
        try {
            value = std::stod(width, &used);
        } catch (const std::exception&) {
            throw InputError(bad + " ('" + width + "' is not a number)");
        }
        if (used != width.size()) throw InputError(bad + " ('" + width + "' is not a number)");
        if (!(value > 0 && std::isfinite(value))) throw InputError(bad + " (a positive number)");
        if (priors.count(name)) throw InputError("--prior: " + name + " has two priors");
        priors[name].width = value;
    }
    return priors;
}

const char* bound_word(const std::string& at_bound) {
    return at_bound == "lower" ? "on its lower bound" : "on its upper bound";
}

std::string identifiability_rule();

Json identifiability_json(const Identifiability& id) {
    Json directions = Json::array();
    for (const Direction& d : id.directions)
        directions.push_back({{"singular_value", d.singular_value},
                              {"relative", d.relative},
                              {"log_std_dev", std::isfinite(d.log_std_dev) ? Json(d.log_std_dev) : Json(nullptr)},
                              {"combination", d.combination},
                              {"vector", d.vector},
                              {"determined", d.determined}});
    return {{"parameters", id.names},
            {"ok", id.ok},  // false: the Jacobian could not be evaluated, no directions
            {"determined", id.determined},
            {"rule", identifiability_rule()},
            {"directions", directions}};
}

// The rule, stated once for the summary, the report and the JSON.
std::string identifiability_rule() {
    char rule[300];
    std::snprintf(rule, sizeof rule,
                  "a combination is determined when its singular value is at least %g of the largest "
                  "and its standard deviation (1 / singular value, from the data alone) below %g in ln units",
                  kDeterminedRelativeSingularValue, kDeterminedLogStdDev);
    return rule;
}

// The singular values as a markdown table.
std::string identifiability_table(const Identifiability& id) {
    std::ostringstream md;
    md << "| # | singular value | relative | std. dev. (ln) | combination | determined |\n"
       << "|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < id.directions.size(); ++k) {
        const Direction& d = id.directions[k];
        char line[600];
        std::snprintf(line, sizeof line, "| %zu | %.3g | %.2g | %.2g | %s | %s |\n", k + 1, d.singular_value,
                      d.relative, d.log_std_dev, d.combination.c_str(), d.determined ? "yes" : "**no**");
        md << line;
    }
    return md.str();
}

// The paper's own simulation of a row, when the row is one of its scenes.
std::optional<double> paper_simulation(const Measurement& m) {
    for (const PaperRow& row : paper_table())
        if (row.shape == m.shape && row.level == m.level && m.level > 0) return row.paper_simulation_m;
    return std::nullopt;
}

// The paper's simulation against its experiment, as the paper's own accuracy to beat.
void paper_errors(double& rms, double& largest) {
    double sum = 0;
    largest = 0;
    const std::vector<PaperRow> rows = paper_table();
    for (const PaperRow& r : rows) {
        const double e = (r.paper_simulation_m - r.experiment_m) / r.experiment_m;
        sum += e * e;
        largest = std::max(largest, std::abs(e));
    }
    rms = std::sqrt(sum / static_cast<double>(rows.size()));
}

double relative(double ours, double measured) { return (ours - measured) / measured; }

Json fit_json(const std::vector<Measurement>& data, const Fit& fit,
              const std::optional<CrossValidation>& cv, const std::vector<std::optional<double>>& before,
              const std::optional<Identifiability>& at_start) {
    Json j;
    j["made_by"] = "ringjump calibrate (" + provenance() + ")";
    Json values = Json::object(), deviations = Json::object(), relative_deviations = Json::object();
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        values[fit.names[i]] = fit.values[i];
        // ln p has standard deviation s: p's is p s to first order.
        deviations[fit.names[i]] = fit.values[i] * fit.log_std_dev[i];
        relative_deviations[fit.names[i]] = fit.log_std_dev[i];
    }
    j["parameters"] = fit.names;
    j["start"] = fit.start;
    j["fitted"] = values;
    j["std_dev"] = deviations;
    j["relative_std_dev"] = relative_deviations;
    Json bounds = Json::object(), priors = Json::object();
    for (std::size_t i = 0; i < fit.names.size(); ++i)
        bounds[fit.names[i]] = fit.at_bound[i].empty() ? Json(nullptr) : Json(fit.at_bound[i]);
    j["at_bound"] = bounds;
    j["held"] = Json::array();
    for (std::size_t i = 0; i < fit.names.size(); ++i)
        if (!fit.free[i]) j["held"].push_back(fit.names[i]);
    for (const auto& [name, prior] : fit.priors)
        priors[name] = {{"centre", *prior.centre}, {"width", prior.width}};
    j["priors"] = priors;
    Json covariance = Json::array();
    for (Eigen::Index a = 0; a < fit.log_covariance.rows(); ++a) {
        Json row = Json::array();
        for (Eigen::Index b = 0; b < fit.log_covariance.cols(); ++b) row.push_back(fit.log_covariance(a, b));
        covariance.push_back(row);
    }
    j["covariance_log"] = covariance;
    Json correlation = Json::array();
    for (Eigen::Index a = 0; a < fit.correlation.rows(); ++a) {
        Json row = Json::array();
        for (Eigen::Index b = 0; b < fit.correlation.cols(); ++b) row.push_back(fit.correlation(a, b));
        correlation.push_back(row);
    }
    j["correlation"] = correlation;
    j["covariance_ok"] = fit.covariance_ok;
    j["covariance_note"] = fit.covariance_note;
    j["identifiability"] = identifiability_json(fit.identifiability);
    if (at_start) j["identifiability_at_start"] = identifiability_json(*at_start);
    j["chi2"] = fit.chi2;
    j["chi2_prior"] = fit.chi2_prior;
    j["dof"] = fit.dof;
    j["chi2_per_dof"] = fit.dof > 0 ? Json(fit.chi2_per_dof) : Json(nullptr);
    Json rows = Json::array();
    for (std::size_t r = 0; r < data.size(); ++r) {
        const Measurement& m = data[r];
        Json row = {{"shape", m.shape},
                    {"level", m.level > 0 ? Json(m.level) : Json(nullptr)},
                    {"stored_energy_J", is_traced(m) ? Json(nullptr) : Json(m.stored_energy_J)},
                    {"measured_m", m.height_m},
                    {"sigma_m", m.sigma_m},
                    {"start_m", before[r] ? Json(*before[r]) : Json(nullptr)},
                    {"fitted_m", fit.simulated_m[r]},
                    {"residual", (fit.simulated_m[r] - m.height_m) / m.sigma_m},
                    {"relative_error", relative(fit.simulated_m[r], m.height_m)}};
        if (const auto paper = paper_simulation(m)) row["paper_simulation_m"] = *paper;
        if (cv) {
            row["leave_one_out_m"] = cv->leave_one_out_m[r];
            row["leave_shape_out_m"] = cv->leave_shape_out_m[r];
        }
        rows.push_back(row);
    }
    j["rows"] = rows;
    j["rms_relative_error"] = fit.rms_relative_error;
    j["max_relative_error"] = fit.max_relative_error;
    j["cv_rms_relative_error"] = cv ? Json(cv->rms_relative_error) : Json(nullptr);
    j["cv_max_relative_error"] = cv ? Json(cv->max_relative_error) : Json(nullptr);
    j["cv_shape_rms_relative_error"] = cv ? Json(cv->shape_rms_relative_error) : Json(nullptr);
    j["cv_shape_max_relative_error"] = cv ? Json(cv->shape_max_relative_error) : Json(nullptr);
    j["solver"] = {{"iterations", fit.iterations},
                   {"initial_cost", fit.initial_cost},
                   {"final_cost", fit.final_cost},
                   {"cost_history", fit.cost_history},
                   {"termination", fit.termination},
                   {"termination_type", fit.termination_type},
                   {"report", fit.summary}};
    return j;
}

void print_summary(const std::vector<Measurement>& data, const Fit& fit,
                   const std::optional<CrossValidation>& cv) {
    std::printf("\n  parameter          start         fitted        std. dev.\n");
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        std::printf("  %-14s %12.5g  %12.5g  %10.2g (%.1f %%)%s\n", fit.names[i].c_str(), fit.start[i],
                    fit.values[i], fit.values[i] * fit.log_std_dev[i], fit.log_std_dev[i] * 100,
                    !fit.free[i] ? "  held (no fitted row uses its shape)" : "");
        if (!fit.at_bound[i].empty())
            std::printf("  ! %s ends %s: its std. dev. is not meaningful (the data would move it further)\n",
                        fit.names[i].c_str(), bound_word(fit.at_bound[i]));
    }
    for (const auto& [name, prior] : fit.priors)
        std::printf("  prior on %s: ln %s ~ N(ln %.5g, %.3g^2)\n", name.c_str(), name.c_str(), *prior.centre,
                    prior.width);
    std::printf("  %s\n\n  identifiability at the fitted values (%d of %zu combinations determined)\n",
                fit.covariance_note.c_str(), fit.identifiability.determined, fit.identifiability.directions.size());
    for (const Direction& d : fit.identifiability.directions)
        std::printf("  %-10s s = %9.3g (%7.2g of the largest)  sd %8.2g  %s\n",
                    d.determined ? "determined" : "NOT", d.singular_value, d.relative, d.log_std_dev,
                    d.combination.c_str());
    std::printf("\n  shape    level  measured [mm]  fitted [mm]  error\n");
    for (std::size_t r = 0; r < data.size(); ++r)
        std::printf("  %-8s %5s  %13.1f  %11.1f  %+5.1f %%\n", data[r].shape.c_str(),
                    data[r].level ? std::to_string(data[r].level).c_str() : "-",
                    data[r].height_m * 1e3, fit.simulated_m[r] * 1e3,
                    relative(fit.simulated_m[r], data[r].height_m) * 100);
    std::printf("\nin sample        RMS %.1f %%, largest %.1f %% (relative height error)\n",
                fit.rms_relative_error * 100, fit.max_relative_error * 100);
    if (cv)
        std::printf("leave one out    RMS %.1f %%, largest %.1f %%\nleave shape out  RMS %.1f %%, "
                    "largest %.1f %%\n",
                    cv->rms_relative_error * 100, cv->max_relative_error * 100,
                    cv->shape_rms_relative_error * 100, cv->shape_max_relative_error * 100);
    if (fit.dof > 0)
        std::printf("chi2             %.3g for %d degrees of freedom: %.3g per degree (prior residuals "
                    "apart: %.3g)\n", fit.chi2, fit.dof, fit.chi2_per_dof, fit.chi2_prior);
    else
        std::printf("chi2             %.3g with %d degrees of freedom: no chi2 per degree (as many free "
                    "parameters as fitted rows, or more)\n", fit.chi2, fit.dof);
    std::printf("solver           %s (%s)\n", fit.summary.c_str(), fit.termination.c_str());
}

void write_report(const std::string& dir, const std::vector<Measurement>& data, const Fit& fit,
                  const std::optional<CrossValidation>& cv,
                  const std::vector<std::optional<double>>& before,
                  const std::vector<StepScanRow>& scan, const CalibrationSettings& settings,
                  const std::string& data_name, const ModelSetup& setup, const Json& json,
                  const Identifiability& at_start) {
    write_file_atomically(dir + "/calibration.json", json.dump(2) + "\n");
    draw_figure("plot_calibration.py", {dir + "/calibration.json", dir + "/calibration.png"});
    std::ostringstream md;
    double paper_rms = 0, paper_max = 0;
    paper_errors(paper_rms, paper_max);
    md << "# Calibration against measured heights\n\n"
       << "Made by `ringjump calibrate --results " << dir << "` (" << provenance() << ") on " << data_name << " (N = "
       << setup.particles << ", dt = ";
    if (setup.run.dt_s) md << *setup.run.dt_s << " s";
    else md << "each model's default step (" << kDefaultTimeStep_s << " s at the paper's constants)";
    md << "; parameters "
       << json["parameters"].dump() << ", loss " << settings.loss << ", central differences in "
       << "ln p with relative step " << settings.relative_step << "; sigma "
       << kDefaultRelativeSigma * 100 << " % of each height where the data give none; "
       << (fit.priors.empty() ? std::string("no priors") : "priors " + json["priors"].dump()) << ").\n\n"
       << "![measured against simulated heights, and the cost](calibration.png)\n\n"
       << "Ceres ends with **" << fit.termination_type << "** after " << fit.iterations << " iterations past the start ("
       << fit.termination << ").\n\n"
       << "## Fitted values\n\n| parameter | paper's value (start) | fitted | std. dev. | relative | on a bound |\n"
       << "|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        char line[300];
        std::snprintf(line, sizeof line, "| %s | %.5g | %.5g | %.2g | %.1f %% | %s |\n", fit.names[i].c_str(),
                      fit.start[i], fit.values[i], fit.values[i] * fit.log_std_dev[i], fit.log_std_dev[i] * 100,
                      !fit.free[i] ? "held" : fit.at_bound[i].empty() ? "no" : ("**" + fit.at_bound[i] + "**").c_str());
        md << line;
    }
    md << "\n";
    for (std::size_t i = 0; i < fit.names.size(); ++i)
        if (!fit.at_bound[i].empty())
            md << "- **" << fit.names[i] << " ends " << bound_word(fit.at_bound[i])
               << "**: its standard deviation is not meaningful (the data would move it further).\n";
    for (const auto& [name, prior] : fit.priors) {
        char line[300];
        std::snprintf(line, sizeof line, "- A Gaussian prior on ln %s about %.5g with a standard deviation of %.3g.\n",
                      name.c_str(), *prior.centre, prior.width);
        md << line;
    }
    {
        char line[400];
        if (fit.dof > 0)
            std::snprintf(line, sizeof line, "- chi2 = %.3g (the data residuals, sigma units) for %d degrees of "
                          "freedom (fitted rows - free parameters): **chi2/dof = %.3g**%s.\n",
                          fit.chi2, fit.dof, fit.chi2_per_dof,
                          fit.priors.empty() ? "" : ("; the prior residuals add " + std::to_string(fit.chi2_prior) + " apart").c_str());
        else
            std::snprintf(line, sizeof line, "- chi2 = %.3g with %d degrees of freedom: no chi2 per degree.\n",
                          fit.chi2, fit.dof);
        md << line;
    }
    md << "\n" << fit.covariance_note << ". Correlations (of ln p):\n\n|   |";
    for (const std::string& n : fit.names) md << " " << n << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < fit.names.size(); ++i) md << "---|";
    md << "\n";
    for (std::size_t a = 0; a < fit.names.size(); ++a) {
        md << "| " << fit.names[a] << " |";
        for (std::size_t b = 0; b < fit.names.size(); ++b) {
            char c[32];
            std::snprintf(c, sizeof c, " %+.2f |", fit.correlation(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)));
            md << c;
        }
        md << "\n";
    }
    md << "\n## Identifiability\n\nThe singular values of the weighted Jacobian d r / d ln p (r the data "
          "residuals in sigma units) and their right singular vectors, as combinations of the named "
          "parameters (components under 0.1 left out); " << identifiability_rule() << ".\n\nAt the fitted "
          "values (" << fit.identifiability.determined << " of " << fit.identifiability.directions.size()
       << " determined):\n\n" << identifiability_table(fit.identifiability)
       << "\nAt the start (the paper's values), for the fitted parameters and the ground damper, "
          "which shows why the default leaves it out (" << at_start.determined << " of "
       << at_start.directions.size() << " determined):\n\n" << identifiability_table(at_start);
    md << "\n## Heights\n\n| shape | level | measured [mm] | paper's simulation [mm] | ours, paper's "
          "constants [mm] | ours, fitted [mm] | error | leave one out [mm] | leave shape out [mm] |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t r = 0; r < data.size(); ++r) {
        const Measurement& m = data[r];
        const auto paper = paper_simulation(m);
        char line[400];
        std::snprintf(line, sizeof line, "| %s | %s | %.0f | %s | %s | %.1f | %+.1f %% | %s | %s |\n",
                      m.shape.c_str(), m.level ? std::to_string(m.level).c_str() : "-", m.height_m * 1e3,
                      paper ? std::to_string(static_cast<int>(std::lround(*paper * 1e3))).c_str() : "-",
                      before[r] ? (std::to_string(static_cast<int>(std::lround(*before[r] * 1e3)))).c_str() : "-",
                      fit.simulated_m[r] * 1e3, relative(fit.simulated_m[r], m.height_m) * 100,
                      cv ? std::to_string(static_cast<int>(std::lround(cv->leave_one_out_m[r] * 1e3))).c_str() : "-",
                      cv ? std::to_string(static_cast<int>(std::lround(cv->leave_shape_out_m[r] * 1e3))).c_str() : "-");
        md << line;
    }
    char errors[800];
    std::snprintf(errors, sizeof errors,
                  "\n## Errors (relative, over the rows)\n\n| | RMS | largest |\n|---|---|---|\n"
                  "| the paper's simulation against its experiment | %.1f %% | %.1f %% |\n"
                  "| ours, fitted (in sample) | %.1f %% | %.1f %% |\n",
                  paper_rms * 100, paper_max * 100, fit.rms_relative_error * 100, fit.max_relative_error * 100);
    md << errors;
    if (cv) {
        std::snprintf(errors, sizeof errors,
                      "| ours, leave one measurement out | %.1f %% | %.1f %% |\n"
                      "| ours, leave one shape out | %.1f %% | %.1f %% |\n",
                      cv->rms_relative_error * 100, cv->max_relative_error * 100,
                      cv->shape_rms_relative_error * 100, cv->shape_max_relative_error * 100);
        md << errors;
    }
    // What the data pin down: relative standard deviations and strong correlations.
    md << "\n## What the fit says about the model\n\n";
    std::vector<std::string> pinned, loose, undetermined;
    for (std::size_t i = 0; i < fit.names.size(); ++i) {
        const double sd = fit.log_std_dev[i];
        if (fit.free[i] && fit.at_bound[i].empty()) (sd < 0.25 ? pinned : sd < 1.0 ? loose : undetermined).push_back(fit.names[i]);
    }
    auto list = [](const std::vector<std::string>& names) {
        std::string out;
        for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
        return out.empty() ? std::string("none") : out;
    };
    md << "- Pinned down by these data (relative standard deviation below 25 %): " << list(pinned)
       << ".\n- Loosely (25-100 %): " << list(loose)
       << ".\n- Not determined (above 100 %: the heights hardly depend on them): "
       << list(undetermined) << ".\n- The data determine " << fit.identifiability.determined << " of the "
       << fit.identifiability.directions.size() << " combinations of the free parameters (the identifiability "
          "table above).\n";
    for (std::size_t a = 0; a < fit.names.size(); ++a)
        for (std::size_t b = a + 1; b < fit.names.size(); ++b) {
            const double r = fit.correlation(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
            if (std::abs(r) > 0.8) {
                char line[200];
                std::snprintf(line, sizeof line, "- %s and %s are correlated (%+.2f): the data fix a "
                              "combination of them more than either.\n",
                              fit.names[a].c_str(), fit.names[b].c_str(), r);
                md << line;
            }
        }
    char verdict[400];
    std::snprintf(verdict, sizeof verdict,
                  "- In sample the fit's RMS error is %.1f %% and its largest %.1f %%, against the "
                  "paper's own %.1f %% and %.1f %%: %s.\n",
                  fit.rms_relative_error * 100, fit.max_relative_error * 100, paper_rms * 100,
                  paper_max * 100,
                  fit.rms_relative_error < paper_rms && fit.max_relative_error < paper_max
                      ? "both below" : "not both below");
    md << verdict;
    md << "\nLeaving a shape out, its dent width (if fitted) cannot be learnt: it goes back to "
          "the preset's, and the constants are refitted on the other shapes; so the "
          "leave-shape-out column tests whether the fit carries over to a shape it has not "
          "seen.\n\n## Cost against iterations\n\nCeres' cost (half the sum "
          "of squared residuals in sigma units), at the start and after each successful step: ";
    for (std::size_t k = 0; k < fit.cost_history.size(); ++k)
        md << (k ? ", " : "") << std::setprecision(4) << fit.cost_history[k];
    md << ". " << fit.summary << "\n\n## The differentiation step\n\nThe gradient component "
          "g = sum_j r_j dr_j/d ln p at the start (the paper's constants), by central "
          "differences over a range of relative steps. The apex moves in small jumps as contact "
          "events cross step boundaries, so tiny steps measure that noise; large ones leave the "
          "local slope. The fit uses the step where g has levelled off.\n\n| parameter |";
    std::vector<double> steps;
    for (const StepScanRow& row : scan)
        if (std::find(steps.begin(), steps.end(), row.relative_step) == steps.end()) steps.push_back(row.relative_step);
    for (double s : steps) md << " h = " << s << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < steps.size(); ++i) md << "---|";
    std::string current;
    for (const StepScanRow& row : scan) {
        if (row.parameter != current) {
            md << "\n| " << row.parameter << " |";
            current = row.parameter;
        }
        char g[32];
        std::snprintf(g, sizeof g, " %.4g |", row.gradient);
        md << g;
    }
    md << "\n";
    write_file_atomically(dir + "/calibration.md", md.str());
}

}  // namespace

int calibrate(const CalibrateOptions& o) {
    if (o.threads < 0) throw InputError("--threads " + std::to_string(o.threads) + ": must be 0 (all cores) or more");
    if (o.particles < 8 || o.particles > kMaxParticles)
        throw InputError("--particles " + std::to_string(o.particles) + ": must be from 8 to " +
                         std::to_string(kMaxParticles));
    if (o.dt_s && !(*o.dt_s > 0 && *o.dt_s <= 1e-3)) throw InputError("--dt: must be in (0, 1e-3] s");
    if (o.max_iterations < 0 || o.max_iterations > 10000)
        throw InputError("--max-iterations " + std::to_string(o.max_iterations) + ": must be from 0 to 10000");
    if (!(o.relative_step > 0 && o.relative_step < 0.5))
        throw InputError("--relative-step: must be in (0, 0.5)");
    const MeasuredData measured = o.data.empty() ? MeasuredData{paper_measurements(), {}} : read_data_file(o.data);
    const std::vector<Measurement>& data = measured.measurements;
    // The ring the data were measured on (a JSON data file's), under the command line's.
    const RingDescription ring = ring_over(measured.ring, o.ring);
    const bool writes = batch::is_root();  // rank 0 writes every output; the fit is everyone's
    if (writes) prepare_output_folder(o.results_dir, "--results");
    // A path spelt as a folder is refused now, as a folder that exists is (exit 4), not after the fit.
    if (writes && !o.save.empty() && o.save.back() == '/')
        throw IoError("--save '" + o.save + "': names a folder; name the constants file to write (FOLDER/fit.json)");
    if (writes) prepare_output_file(o.save, "--save");
    if (o.threads > 0) omp_set_num_threads(capped_threads(o.threads));
    CalibrationSettings settings;
    settings.parameters = o.parameters.empty() ? default_parameters(data) : split_names(o.parameters);
    settings.priors = parse_priors(o.priors);
    settings.loss = o.loss;
    settings.relative_step = o.relative_step;
    settings.max_iterations = o.max_iterations;
    settings.progress = !o.quiet && writes;
    ModelSetup setup = make_setup(data, o.particles, o.dt_s);
    if (!ring.empty()) setup.constants = apply_ring(ring, setup.constants, "the ring");
    for (const std::string& name : settings.parameters) (void)parameter_value(setup, name);
    // Before any run: a prior on a parameter that is not fitted would be silently ignored.
    for (const auto& [name, prior] : settings.priors)
        if (std::find(settings.parameters.begin(), settings.parameters.end(), name) == settings.parameters.end())
            throw InputError("--prior " + name + ": " + name + " is not a fitted parameter (add it to --params)");

    const std::vector<std::optional<double>> before = simulate_heights(setup, data);
    for (std::size_t r = 0; r < data.size(); ++r)
        if (!before[r])
            throw InputError(data[r].where + ": cannot be simulated at the start values (the shape "
                             "is not valid at this energy, or the run is unstable at this dt)");
    std::vector<StepScanRow> scan;
    std::optional<Identifiability> at_start;
    if (!o.results_dir.empty()) {
        if (!o.quiet && writes) std::cerr << "calibrate: scanning the differentiation step\n";
        scan = step_scan(setup, data, settings.parameters, {1e-4, 1e-3, 5e-3, 2e-2, 5e-2, 2e-1});
        // The fitted set with the ground damper, at the start: why the default leaves it out.
        std::vector<std::string> studied = settings.parameters;
        if (std::find(studied.begin(), studied.end(), "b_ground") == studied.end()) studied.push_back("b_ground");
        if (!o.quiet && writes) std::cerr << "calibrate: identifiability at the start values\n";
        at_start = identifiability(setup, data, studied, settings);
    }
    const Fit fit = calibrate(setup, data, settings);
    if (!std::isfinite(fit.final_cost))
        throw UnstableError("the fit's cost is not finite (" + std::to_string(fit.final_cost) + ")");
    std::optional<CrossValidation> cv;
    if (!o.no_cv) cv = cross_validate(setup, fit, data, settings);
    const Json json = fit_json(data, fit, cv, before, at_start);
    if (!writes) return 0;
    if (!o.results_dir.empty())
        write_report(o.results_dir, data, fit, cv, before, scan, settings,
                     o.data.empty() ? "the paper's 12 measured heights (Table I)" : "'" + o.data + "'",
                     setup, json, *at_start);
    if (!o.save.empty()) {
        const ConstantsFile saved = fit_constants_file(
            setup, fit, data, o.data.empty() ? "the paper's 12 measured heights (Table I)" : o.data);
        const std::string text = constants_file_json(saved).dump(2) + "\n";
        (void)parse_constants_file(nlohmann::json::parse(text), o.save);  // what is saved reads back
        write_file_atomically(o.save, text);
    }
    if (o.json)
        std::cout << json.dump(2) << "\n";
    else
        print_summary(data, fit, cv);
    if (!o.save.empty() && !o.json) std::cout << "saved the fit to " << o.save << " (use it with --constants)\n";
    return 0;
}

void setup_calibrate(CLI::App& app) {
    auto o = std::make_shared<CalibrateOptions>();
    auto ring = std::make_shared<RingOptions>();
    CLI::App* command = app.add_subcommand(
        "calibrate", "fit the model's constants (and the presets' dent widths) to measured heights");
    command->add_option("--data", o->data,
                        "CSV: shape, level or stored_energy_J, height_mm, [sigma_mm]; or JSON: "
                        "{\"ring\": {...}, \"measurements\": [{\"shape\": ..., \"level\": ..., "
                        "\"height_mm\": ...}]} (default: the paper's Table I)");
    ring->add_to(*command);
    command->add_option("--params", o->parameters,
                        "comma-separated: k_bend, b_bend, k_ground, b_ground, mu_static, "
                        "mu_kinetic, SHAPE.width (default b_bend and the four presets' .width)");
    command->add_option("--prior", o->priors,
                        "NAME=WIDTH,...: a Gaussian prior on ln NAME about its start (the paper's) "
                        "value, WIDTH the std dev of ln NAME (1: a factor e); NAME must be fitted");
    command->add_option("--loss", o->loss, "none, huber, cauchy or soft_l1 (scale one sigma)")
        ->check(CLI::IsMember({"none", "huber", "cauchy", "soft_l1"}))
        ->capture_default_str();
    command->add_option("--relative-step", o->relative_step,
                        "central-difference step, relative")->capture_default_str();
    command->add_option("--max-iterations", o->max_iterations, "Ceres iterations")
        ->capture_default_str();
    command->add_option("--particles", o->particles, "particle count")->capture_default_str();
    command->add_option("--dt", o->dt_s,
                        "time step [s] (default: each model's own, 1.5e-5 at the paper's constants, less for a nearly undamped or a heavily damped ring)");
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    command->add_flag("--no-cv", o->no_cv, "skip the cross-validation refits");
    command->add_flag("--json", o->json, "print one JSON object instead of the summary");
    command->add_flag("--quiet", o->quiet, "no progress lines");
    command->add_option("--save", o->save,
                        "write the fit as a constants file (FIT.json) for --constants elsewhere")
        // Checked as parsed: an empty path would be taken for no --save and ignored.
        ->check(CLI::Validator(
            [](std::string& path) -> std::string {
                return path.empty() ? "an empty path: name the constants file to write (FIT.json)" : "";
            },
            "FILE", "constants file"));
    command->add_option("--results", o->results_dir,
                        "write calibration.md and calibration.json here (with a step scan)");
    examples(*command, {"calibrate --save fit.json", "calibrate --data my-heights.csv --params b_bend,k_ground",
                        "calibrate --params b_bend,b_ground --prior b_ground=1",
                        "calibrate --results results --quiet"});
    on_run(*command, [o, ring] {
        refuse_output_onto_inputs({"--save", o->save}, {{"--data", o->data}, {"--ring", ring->ring}});
        o->ring = ring->description();
        return calibrate(*o);
    });
}

}  // namespace ringjump::commands
