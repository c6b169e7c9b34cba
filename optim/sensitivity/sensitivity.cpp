#include <ringjump/optim/sensitivity/sensitivity.hpp>

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstring>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <exception>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/io/constants_file.hpp>
#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/input_file.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/scene.hpp>
#include <ringjump/sim/shapes/shapes.hpp>
#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/model/version.hpp>

#include <ringjump/optim/search/objective.hpp>
#include <ringjump/optim/sensitivity/sensitivity_methods.hpp>
#include <ringjump/sim/io/embedded_problems.hpp>

namespace ringjump::optim {

namespace {

using Json = nlohmann::json;

Eigen::VectorXd unit_to_values(const Study& study, const Eigen::VectorXd& unit) {
    const int k = static_cast<int>(study.parameters.size());
    Eigen::VectorXd lower(k), upper(k);
    std::vector<bool> log_scale(k);
    for (int i = 0; i < k; ++i) {
        lower(i) = study.parameters[i].lower;
        upper(i) = study.parameters[i].upper;
        log_scale[i] = study.parameters[i].log_scale;
    }
    return to_range(unit, lower, upper, log_scale);
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
    const double n = static_cast<double>(a.size());
    if (a.size() < 3) return 0;
    double ma = 0, mb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
    double sab = 0, saa = 0, sbb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0;
}

Json vector_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// A matrix as nested arrays, row by row (SALib's S2[i][l]), NaN as null (JSON has no NaN).
Json matrix_json(const Eigen::MatrixXd& m) {
    Json rows = Json::array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
        Json row = Json::array();
        for (Eigen::Index l = 0; l < m.cols(); ++l)
            row.push_back(std::isnan(m(i, l)) ? Json(nullptr) : Json(m(i, l)));
        rows.push_back(row);
    }
    return rows;
}

}  // namespace

namespace {

// Most runs one study may hold (its design's rows): a Sobol study of 8 parameters at 4096 base
// samples is 4e4; beyond a million no shard finishes in a day.
constexpr long kMaxStudyRows = 1'000'000;

// A study's name becomes a file name in the results folder: letters, digits, '-', '_', '.'.
bool is_plain_name(const std::string& name) {
    if (name.empty() || name[0] == '.' || name.size() > 200) return false;
    for (char c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') return false;
    return true;
}

long design_rows(const Study& s) {
    const long k = static_cast<long>(s.parameters.size());
    if (s.method == "sweep") return k * s.points;
    if (s.method == "local") return 1 + 2 * k * static_cast<long>(s.relative_steps.size());
    if (s.method == "morris") return static_cast<long>(s.trajectories) * (k + 1);
    return static_cast<long>(s.base_samples) * (s.second_order ? 2 * k + 2 : k + 2);
}

// The unit-cube coordinates of an imported design's rows (linear in the bounds: such a study
// has no log-scale parameter), so that Morris effects are per whole range as for a native one.
Eigen::MatrixXd imported_unit_design(const Study& s) {
    Eigen::MatrixXd unit = s.imported_design;
    for (std::size_t i = 0; i < s.parameters.size(); ++i) {
        const StudyParameter& p = s.parameters[i];
        auto column = unit.col(static_cast<Eigen::Index>(i));
        column = (column.array() - p.lower) / (p.upper - p.lower);
    }
    return unit;
}

// Reads the study's "design" file and sets N from its rows: InputError (naming the study, the
// key and the file) unless the rows fit the method's layout.
void import_design(Study& s, const Json& document, const JsonReader& read, const std::string& parameters_key) {
    if (s.method != "sobol" && s.method != "morris")
        read.fail("design", "a design file serves the sobol and morris methods only");
    for (const char* sized : {"base_samples", "trajectories"})
        if (document.contains(sized)) read.fail(sized, "set by the rows of the design file; remove it");
    const auto k = static_cast<Eigen::Index>(s.parameters.size());
    Eigen::VectorXd lower(k), upper(k);
    for (Eigen::Index i = 0; i < k; ++i) {
        const StudyParameter& p = s.parameters[static_cast<std::size_t>(i)];
        if (p.log_scale)
            read.fail(parameters_key, "'" + p.name + "': a design file holds the values themselves; drop 'log'");
        lower(i) = p.lower;
        upper(i) = p.upper;
    }
    try {
        std::vector<std::string> names;
        for (const StudyParameter& p : s.parameters) names.push_back(p.name);
        s.imported_design = read_design_file(s.design_file, lower, upper, names);
    } catch (const InputError& e) {
        read.fail("design", e.what());
    }
    const long rows = s.imported_design.rows();
    const std::string file = s.design_file + ": ";
    if (s.method == "sobol") {
        const long block = s.second_order ? 2 * k + 2 : k + 2;
        if (rows % block != 0 || rows / block < 2)
            read.fail("design", file + std::to_string(rows) + " rows: not N (" +
                                    (s.second_order ? "2k + 2" : "k + 2") + ") = N " + std::to_string(block) +
                                    " with N >= 2 (second_order " + (s.second_order ? "true" : "false") +
                                    ", as SALib's calc_second_order)");
        s.base_samples = static_cast<int>(rows / block);
        return;
    }
    if (rows % (k + 1) != 0 || rows / (k + 1) < 2)
        read.fail("design", file + std::to_string(rows) + " rows: not r (k + 1) = r " + std::to_string(k + 1) +
                                " with r >= 2 trajectories");
    s.trajectories = static_cast<int>(rows / (k + 1));
    try {  // the trajectories' structure: each step moves one coordinate, each coordinate once
        (void)morris_indices(imported_unit_design(s), Eigen::VectorXd::Zero(rows), static_cast<int>(k),
                             s.trajectories, 0);
    } catch (const std::invalid_argument& e) {
        read.fail("design", file + e.what() + " (rows counted from 0, comment lines left out)");
    }
}

}  // namespace

namespace {
// The standard deviation of ln p in a constants file's posterior; nothing when it has none.
std::optional<double> posterior_std_log(const ConstantsFile& file, const std::string& name) {
    if (!file.posterior) return std::nullopt;
    const Posterior& p = *file.posterior;
    for (std::size_t i = 0; i < p.parameters.size(); ++i)
        if (p.parameters[i] == name) {
            const auto k = static_cast<Eigen::Index>(i);
            return std::sqrt(std::max(p.covariance_log(k, k), 0.0));
        }
    return std::nullopt;
}
}  // namespace

namespace {

// The study's constants: its constants file (relative to the study's folder), then its ring
// over the given ring. Returns the file read (empty when none), for the posterior's ranges.
ConstantsFile read_study_constants(Study& s, const Json& document, const JsonReader& read,
                                   const std::string& where, const RingDescription& given_ring) {
    ConstantsFile constants_file;
    if (document.contains("constants")) {
        const std::filesystem::path file = read.text(document.at("constants"), "constants");
        const std::filesystem::path full =
            file.is_absolute() ? file : std::filesystem::path(where).parent_path() / file;
        s.constants_file = std::filesystem::absolute(full).lexically_normal().string();
        s.document["constants"] = s.constants_file;
        try {
            constants_file = read_constants_file(s.constants_file);
            s.constants = apply_constants(constants_file);
        } catch (const InputError& e) {
            read.fail("constants", e.what());
        }
    }
    const RingDescription ring = ring_over(
        document.contains("ring") ? parse_ring(document.at("ring"), where) : RingDescription{}, given_ring);
    if (!ring.empty()) s.constants = apply_ring(ring, s.constants, where + ": ring");
    return constants_file;
}

// The checks of one parameter, the same in both forms; `path` names it in messages.
void add_parameter(Study& s, const JsonReader& read, const StudyParameter& p, const std::string& path,
                   const std::string& name_path) {
    for (const StudyParameter& q : s.parameters)
        if (q.name == p.name) read.fail(name_path, "'" + p.name + "' is listed twice");
    const bool ranged = s.method != "local";
    if (!(p.lower < p.upper)) read.fail(path, "lower must be below upper");
    if (p.log_scale && !(p.lower > 0)) read.fail(path, "a log range needs lower > 0");
    // The numerics have ranges of their own: a step that cannot run, a ring too small.
    if (ranged && p.name == "particles" && !(p.lower >= 8 && p.upper <= kMaxParticles))
        read.fail(path, "particles must stay from 8 to " + std::to_string(kMaxParticles));
    if (ranged && p.name == "dt_s" && !(p.lower >= 1e-9 && p.upper <= 1e-3))
        read.fail(path, "dt_s must stay from 1e-9 to 1e-3 s");
    s.parameters.push_back(p);
}

// "parameters": [{name, lower, upper, log} or {name, sigmas}, ...].
void read_parameters(Study& s, const Json& value, const JsonReader& read,
                     const ConstantsFile& constants_file) {
    const std::string key = "parameters";
    if (!value.is_array() || value.empty()) read.fail(key, "expected a non-empty array");
    if (value.size() > 100) read.fail(key, "more than 100 parameters");
    for (std::size_t i = 0; i < value.size(); ++i) {
        const std::string path = "parameters[" + std::to_string(i) + "]";
        read.only_keys(value[i], path, {"name", "lower", "upper", "log", "sigmas"});
        StudyParameter p;
        p.name = read.text(read.member(value[i], path, "name"), path + ".name");
        // A local study steps about the scene's own values: it needs no range.
        const bool ranged = s.method != "local";
        if (value[i].contains("sigmas")) {
            if (value[i].contains("lower") || value[i].contains("upper") || value[i].contains("log"))
                read.fail(path, "give 'sigmas' or a range (lower, upper, log), not both");
            const double sigmas = read.number_in(value[i]["sigmas"], path + ".sigmas", 0.1, 5,
                                                 "from 0.1 to 5 standard deviations");
            const std::optional<double> sd = posterior_std_log(constants_file, p.name);
            if (!sd)
                read.fail(path + ".sigmas", "'" + p.name + "' has no posterior in " +
                                                (s.constants_file.empty() ? std::string("the study (give \"constants\": FILE, or --constants FILE)")
                                                                          : "'" + s.constants_file + "'"));
            if (!(*sd > 0)) read.fail(path + ".sigmas", "'" + p.name + "' has no spread in its posterior");
            const double centre = file_value(constants_file, p.name);
            p.lower = centre * std::exp(-sigmas * *sd);
            p.upper = centre * std::exp(sigmas * *sd);
            p.log_scale = true;
        } else {
            p.lower = ranged ? read.number(read.member(value[i], path, "lower"), path + ".lower") : 0;
            p.upper = ranged ? read.number(read.member(value[i], path, "upper"), path + ".upper") : 1;
            if (value[i].contains("log")) p.log_scale = read.flag(value[i]["log"], path + ".log");
        }
        add_parameter(s, read, p, path, path + ".name");
    }
}

void read_salib_problem(Study& s, const Json& value, const JsonReader& read) {
    const std::string key = "problem";
    // SALib's problem dict: {"num_vars": D, "names": [...], "bounds": [[lo, hi], ...]},
    // each parameter uniform on its bounds. Groups and other distributions change what
    // the design and the indices mean; they are refused rather than ignored.
    read.only_keys(value, key, {"num_vars", "names", "bounds", "groups", "dists"});
    if (value.contains("groups") && !value["groups"].is_null())
        read.fail("problem.groups", "groups are not supported: each parameter is its own factor "
                                    "(remove 'groups')");
    const long n = read.whole_in(read.member(value, key, "num_vars"), "problem.num_vars", 1, 100);
    const Json& names = read.array(read.member(value, key, "names"), "problem.names");
    const Json& bounds = read.array(read.member(value, key, "bounds"), "problem.bounds");
    if (static_cast<long>(names.size()) != n)
        read.fail("problem.names", std::to_string(names.size()) + " names, but num_vars is " + std::to_string(n));
    if (static_cast<long>(bounds.size()) != n)
        read.fail("problem.bounds", std::to_string(bounds.size()) + " bounds, but num_vars is " + std::to_string(n));
    if (value.contains("dists")) {
        const Json& dists = read.array(value["dists"], "problem.dists");
        if (static_cast<long>(dists.size()) != n)
            read.fail("problem.dists", std::to_string(dists.size()) + " dists, but num_vars is " + std::to_string(n));
        for (std::size_t i = 0; i < dists.size(); ++i) {
            const std::string path = "problem.dists[" + std::to_string(i) + "]";
            const std::string d = read.text(dists[i], path);
            if (d != "unif")
                read.fail(path, "'" + d + "': only uniform distributions ('unif') are supported");
        }
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
        const std::string path = "problem.bounds[" + std::to_string(i) + "]";
        StudyParameter p;
        p.name = read.text(names[i], "problem.names[" + std::to_string(i) + "]");
        const std::vector<double> range = read.numbers(bounds[i], path);
        if (range.size() != 2) read.fail(path, "expected [lower, upper]");
        p.lower = range[0];
        p.upper = range[1];
        add_parameter(s, read, p, path, "problem.names[" + std::to_string(i) + "]");
    }
}

// The checks over the whole study once its keys are read, and its shape read once.
void check_study(Study& s, const Json& document, const JsonReader& read, const std::string& where,
                 const ConstantsFile& constants_file) {
    if (s.parameters.empty()) read.fail("(top)", "missing key 'parameters' (or a SALib 'problem')");
    const std::string parameters_key = document.contains("problem") ? "problem" : "parameters";
    if (s.method != "sweep" && s.method != "local" && s.method != "morris" && s.method != "sobol")
        read.fail("method", "'" + s.method + "' is not sweep, local, morris or sobol");
    if (s.level && s.stored_energy_J) read.fail("(top)", "give a level or a stored_energy_J, not both");
    if (!s.design_file.empty()) import_design(s, document, read, parameters_key);
    if (design_rows(s) > kMaxStudyRows)
        read.fail("(top)", "the design has " + std::to_string(design_rows(s)) +
                               " runs, above the limit of " + std::to_string(kMaxStudyRows));
    try {  // read once: every run of the study starts from it
        s.shape_problem = is_preset(s.shape) ? preset_problem(s.shape) : load_shape_problem(s.shape);
        if (const auto w = constants_file.shape_widths.find(s.shape); w != constants_file.shape_widths.end())
            apply_fitted_width(s.shape_problem.spec, w->second, s.shape);
    } catch (const InputError& e) {
        read.fail("shape", e.what());
    }
    for (double h : s.relative_steps)
        if (!(h > 0 && h < 1)) read.fail("relative_steps", "each in (0, 1)");
    // Every name must be usable on this scene: try the base point.
    try {
        const Eigen::VectorXd base = base_values(s);
        for (std::size_t i = 0; i < s.parameters.size(); ++i)
            if (s.method == "local" && !(base(static_cast<Eigen::Index>(i)) > 0))
                read.fail(parameters_key + "[" + std::to_string(i) + "]", "a local elasticity needs a positive base value");
    } catch (const InputError& e) {
        if (std::string(e.what()).rfind(where, 0) == 0) throw;
        read.fail(parameters_key, e.what());
    }
}

}  // namespace

Study parse_study(const Json& document, const std::string& where, const RingDescription& given_ring) {
    const JsonReader read{where};
    read.object(document, "(top)");
    Study s;
    s.document = document;
    s.name = std::filesystem::path(where).stem().string();
    if (document.contains("method")) s.method = read.text(document.at("method"), "method");
    if (document.contains("parameters") && document.contains("problem"))
        read.fail("(top)", "give 'parameters' or a SALib 'problem', not both");
    const ConstantsFile constants_file = read_study_constants(s, document, read, where, given_ring);
    for (const auto& [key, value] : document.items()) {
        if (key == "description") s.description = read.text(value, key);
        else if (key == "constants" || key == "ring") continue;  // read first: the ranges may come from it
        else if (key == "shape") s.shape = read.text(value, key);
        else if (key == "level") s.level = static_cast<int>(read.whole_in(value, key, 1, 3));
        else if (key == "stored_energy_J")
            s.stored_energy_J = read.number_in(value, key, kMinStoredEnergy_J, 100,
                                               "from " + JsonReader::readable(kMinStoredEnergy_J) + " to 100 J");
        else if (key == "particles") s.particles = static_cast<int>(read.whole_in(value, key, 8, kMaxParticles));
        else if (key == "dt_s") s.dt_s = read.number_in(value, key, 1e-9, 1e-3, "from 1e-9 to 1e-3 s");
        else if (key == "method") s.method = read.text(value, key);
        else if (key == "points") s.points = static_cast<int>(read.whole_in(value, key, 2, 100000));
        else if (key == "relative_steps") {
            s.relative_steps = read.numbers(value, key);
            if (s.relative_steps.empty() || s.relative_steps.size() > 100)
                read.fail(key, "expected 1 to 100 steps");
        } else if (key == "trajectories") s.trajectories = static_cast<int>(read.whole_in(value, key, 2, 100000));
        else if (key == "levels") s.levels = static_cast<int>(read.whole_in(value, key, 2, 1000));
        else if (key == "base_samples") s.base_samples = static_cast<int>(read.whole_in(value, key, 2, 1000000));
        else if (key == "second_order") s.second_order = read.flag(value, key);
        else if (key == "design") {
            const std::filesystem::path file = read.text(value, key);
            // Relative to the study file's folder, then absolute (see Study::design_file).
            const std::filesystem::path full =
                file.is_absolute() ? file : std::filesystem::path(where).parent_path() / file;
            s.design_file = std::filesystem::absolute(full).lexically_normal().string();
            s.document["design"] = s.design_file;
        }
        else if (key == "bootstrap") s.bootstrap = static_cast<int>(read.whole_in(value, key, 0, 100000));
        else if (key == "seed") s.seed = static_cast<std::uint64_t>(read.whole_in(value, key, 0, 1L << 52));
        else if (key == "parameters") read_parameters(s, value, read, constants_file);
        else if (key == "problem") read_salib_problem(s, value, read);
        else read.fail(key, "unknown key");
    }
    check_study(s, document, read, where, constants_file);
    return s;
}

void write_design_file(const std::string& path, const std::vector<std::string>& names,
                       const Eigen::MatrixXd& design) {
    std::ostringstream out;
    out << "#";
    for (const std::string& n : names) out << " " << n;
    out << "\n";
    char number[40];
    for (Eigen::Index r = 0; r < design.rows(); ++r) {
        for (Eigen::Index c = 0; c < design.cols(); ++c) {
            // numpy.savetxt's default format; 19 significant digits give every double back.
            std::snprintf(number, sizeof number, "%s%.18e", c ? " " : "", design(r, c));
            out << number;
        }
        out << "\n";
    }
    write_file_atomically(path, out.str());
}

Eigen::MatrixXd read_design_file(const std::string& path, const Eigen::VectorXd& lower,
                                 const Eigen::VectorXd& upper, const std::vector<std::string>& names) {
    const std::string text = read_text_file(path, "design");
    const Eigen::Index k = lower.size();
    std::vector<double> values;
    std::istringstream in(text);
    std::string line;
    for (long number = 1; std::getline(in, line); ++number) {
        if (number == 1 && !names.empty() && trim_blanks(line).rfind('#', 0) == 0) {
            std::istringstream header(trim_blanks(line).substr(1));
            std::vector<std::string> words;
            for (std::string word; header >> word;) words.push_back(word);
            bool names_one = false;
            for (const std::string& w : words) names_one = names_one || std::find(names.begin(), names.end(), w) != names.end();
            if ((names_one || words.size() == names.size()) && words != names) {
                std::string expected;
                for (const std::string& n : names) expected += " " + n;
                throw InputError(path + ":1: the names line '" + trim_blanks(line) + "' is not the study's parameters, in order (#" +
                                 expected + "): a design for other parameters, or with its columns in another order");
            }
        }
        // As numpy.loadtxt: '#' starts a comment anywhere, a line of blanks holds no row; a
        // Windows line end is a blank.
        const std::string t = trim_blanks(line.substr(0, line.find('#')));
        if (t.find_first_not_of(" \t\r") == std::string::npos) continue;
        const std::string where = path + ":" + std::to_string(number);
        std::istringstream fields(t);
        std::string field;
        Eigen::Index c = 0;
        for (; fields >> field; ++c) {
            if (c == k)
                throw InputError(where + ": more than " + std::to_string(k) + " values (one per parameter)");
            const auto v = parse_finite_number(field);
            if (!v)
                throw InputError(where + ": value " + std::to_string(c + 1) + ": '" + field +
                                 "' is not a finite number (values are separated by spaces)");
            if (!(*v >= lower(c) && *v <= upper(c)))
                throw InputError(where + ": value " + std::to_string(c + 1) + ": " + field + " is outside its bounds [" +
                                 JsonReader::readable(lower(c)) + ", " + JsonReader::readable(upper(c)) + "]");
            values.push_back(*v);
        }
        if (c < k)
            throw InputError(where + ": " + std::to_string(c) + " values, expected " + std::to_string(k) +
                             " (one per parameter)");
        if (static_cast<long>(values.size()) / k > kMaxStudyRows)
            throw InputError(where + ": more rows than the limit of " + std::to_string(kMaxStudyRows) + " runs");
    }
    if (values.empty()) throw InputError(path + ": no rows");
    const auto rows = static_cast<Eigen::Index>(values.size()) / k;
    Eigen::MatrixXd design(rows, k);
    for (Eigen::Index r = 0; r < rows; ++r)
        for (Eigen::Index c = 0; c < k; ++c) design(r, c) = values[static_cast<std::size_t>(r * k + c)];
    return design;
}

void validate_scene(const Study& study) {
    const JsonReader read{study.name};
    try {
        const Model model = make_model(study.constants, study.particles);
        ShapeSpec spec = study.shape_problem.spec;
        spec.stored_energy_J = study.stored_energy_J ? *study.stored_energy_J
                               : study.level       ? level_energy(*study.level)
                                                   : study.shape_problem.stored_energy_J.value_or(level_energy(3));
        const ShapeResult built = build_shape(model, spec);
        if (!built.validity.valid())
            read.fail("scene", "the shape '" + study.shape + "' cannot be built at the study's energy and " +
                                   std::to_string(study.particles) + " particles: " + built.validity.problems());
    } catch (const InputError& e) {
        if (std::string(e.what()).rfind(study.name + ": ", 0) == 0) throw;
        read.fail("scene", e.what());
    }
}

Study load_study(const std::string& name_or_path, const std::string& constants_file,
                 const RingDescription& given_ring) {
    std::error_code error;
    Json document;
    if (!std::filesystem::exists(name_or_path, error)) {
        const char* text = embedded_problem_text(name_or_path);
        if (!text || name_or_path.rfind("study-", 0) != 0)
            throw InputError("study '" + name_or_path + "': no such file or embedded study "
                             "(embedded: problems/study-*.json)");
        document = parse_json_strict(text, name_or_path);
    } else {
        document = read_json_file(name_or_path);
    }
    if (!constants_file.empty()) {
        if (document.is_object() && document.contains("constants"))
            throw InputError(name_or_path + ": the study names its own \"constants\"; drop --constants or the key");
        if (document.is_object())
            document["constants"] = std::filesystem::absolute(constants_file).lexically_normal().string();
    }
    return parse_study(document, name_or_path, given_ring);
}

Eigen::VectorXd base_values(const Study& study) {
    const PhysicalConstants& constants = study.constants;
    const ShapeProblem& shape = study.shape_problem;
    Eigen::VectorXd base(static_cast<Eigen::Index>(study.parameters.size()));
    for (std::size_t i = 0; i < study.parameters.size(); ++i) {
        const std::string& name = study.parameters[i].name;
        const auto k = static_cast<Eigen::Index>(i);
        if (is_constant_name(name)) base(k) = constant_value(constants, name);
        else if (name == "dt_s")
            base(k) = study.dt_s.value_or(default_time_step(make_model(constants, study.particles)));
        else if (name == "particles") base(k) = study.particles;
        else base(k) = profile_parameter(shape.spec.profile, name);  // InputError if unknown
    }
    return base;
}

Eigen::MatrixXd study_design(const Study& study) {
    if (!study.design_file.empty()) return study.imported_design;
    const int k = static_cast<int>(study.parameters.size());
    const Eigen::VectorXd base = base_values(study);
    if (study.method == "sweep") {
        Eigen::MatrixXd d(k * study.points, k);
        for (int p = 0; p < k; ++p)
            for (int g = 0; g < study.points; ++g) {
                const StudyParameter& sp = study.parameters[p];
                const double u = static_cast<double>(g) / (study.points - 1);
                Eigen::VectorXd row = base;
                row(p) = sp.log_scale ? sp.lower * std::pow(sp.upper / sp.lower, u)
                                      : sp.lower + u * (sp.upper - sp.lower);
                d.row(p * study.points + g) = row.transpose();
            }
        return d;
    }
    if (study.method == "local") {
        const int steps = static_cast<int>(study.relative_steps.size());
        Eigen::MatrixXd d(1 + 2 * k * steps, k);
        d.row(0) = base.transpose();
        int r = 1;
        for (double h : study.relative_steps)
            for (int p = 0; p < k; ++p)
                for (double sign : {+1.0, -1.0}) {
                    Eigen::VectorXd row = base;
                    row(p) *= std::exp(sign * std::log1p(h));
                    d.row(r++) = row.transpose();
                }
        return d;
    }
    const Eigen::MatrixXd unit = study.method == "morris"
                                     ? morris_design(k, study.trajectories, study.levels, study.seed)
                                     : saltelli_design(k, study.base_samples, study.seed, study.second_order);
    Eigen::MatrixXd d(unit.rows(), k);
    for (Eigen::Index r = 0; r < unit.rows(); ++r)
        d.row(r) = unit_to_values(study, unit.row(r).transpose()).transpose();
    return d;
}

StudyOutputs run_point(const Study& study, const Eigen::VectorXd& values) {
    StudyOutputs out;
    try {
        PhysicalConstants constants = study.constants;
        ShapeProblem shape = study.shape_problem;
        int particles = study.particles;
        RunOptions run;
        run.dt_s = study.dt_s;
        for (std::size_t i = 0; i < study.parameters.size(); ++i) {
            const std::string& name = study.parameters[i].name;
            const double v = values(static_cast<Eigen::Index>(i));
            if (is_constant_name(name)) set_constant(constants, name, v);
            else if (name == "dt_s") run.dt_s = v;
            else if (name == "particles") particles = static_cast<int>(std::lround(v));
            else set_profile_parameter(shape.spec.profile, name, v);
        }
        const Model model = make_model(constants, particles);
        ShapeSpec spec = shape.spec;
        spec.stored_energy_J = study.stored_energy_J ? *study.stored_energy_J
                               : study.level       ? level_energy(*study.level)
                                                   : shape.stored_energy_J.value_or(level_energy(3));
        const ShapeResult built = build_shape(model, spec);
        if (!built.validity.valid()) {
            out.failure = "invalid shape: " + built.validity.problems();
            return out;
        }
        const Outcome o = simulate({model, built.position}, run);
        if (o.status != RunStatus::ok) {
            out.failure = "unstable: " + o.message;
            return out;
        }
        out.ok = true;
        out.apex_height_m = o.apex_height_m;
        out.conversion = o.conversion;
        out.takeoff_time_s = o.took_off ? o.takeoff_time_s : 0;
        out.peak_ground_force_N = o.peak_ground_force_N;
        out.ground_impulse_Ns = o.ground_impulse_Ns;
    } catch (const InputError& e) {
        out.failure = e.what();
    }
    return out;
}

// A run's outputs as bytes between MPI ranks (batch.hpp).
void put(batch::Writer& w, const StudyOutputs& o) {
    w.raw(static_cast<std::uint8_t>(o.ok));
    w.text(o.failure);
    for (const double x : {o.apex_height_m, o.conversion, o.takeoff_time_s, o.peak_ground_force_N,
                           o.ground_impulse_Ns})
        w.raw(x);
}
void get(batch::Reader& r, StudyOutputs& o) {
    o.ok = r.raw<std::uint8_t>() != 0;
    o.failure = r.text();
    for (double* x : {&o.apex_height_m, &o.conversion, &o.takeoff_time_s, &o.peak_ground_force_N,
                      &o.ground_impulse_Ns})
        *x = r.raw<double>();
}

std::vector<StudyRow> run_shard(const Study& study, int shard, int shards, bool progress) {
    if (shards < 1 || shard < 0 || shard >= shards)
        throw InputError("shard " + std::to_string(shard + 1) + "/" + std::to_string(shards) +
                         ": give I/N with 1 <= I <= N");
    const Eigen::MatrixXd design = study_design(study);
    std::vector<StudyRow> rows;
    for (Eigen::Index r = shard; r < design.rows(); r += shards)
        rows.push_back({static_cast<long>(r), design.row(r).transpose(), {}});
    const int count = static_cast<int>(rows.size());
    // The bar counts this rank's runs (rank 0's alone draws it): with several ranks, each runs
    // an equal share of the rows.
    const int local = batch::share(count);
    std::atomic<int> done = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double last = -1;
    const bool tty = isatty(fileno(stderr));
    const bool bar = progress && batch::is_root() && local > 0;
    const std::vector<StudyOutputs> outputs = batch::run<StudyOutputs>(count, [&](int i) {
        const StudyOutputs out = run_point(study, rows[static_cast<std::size_t>(i)].values);
        const int now = ++done;
        if (bar) {
#pragma omp critical(study_progress)
            {
                const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                if (t - last > (tty ? 0.25 : 10.0) || now == local) {
                    last = t;
                    std::fprintf(stderr, "%ssensitivity [%-24.*s] %d/%d runs, %.0f s, ETA %.0f s%s",
                                 tty ? "\r" : "", 24 * now / local, "########################",
                                 now, local, t, t * (local - now) / now, tty ? "   " : "\n");
                    if (tty && now == local) std::fputc('\n', stderr);
                }
            }
        }
        return out;
    });
    for (int i = 0; i < count; ++i) rows[static_cast<std::size_t>(i)].outputs = outputs[static_cast<std::size_t>(i)];
    return rows;
}

namespace {

const char* const kOutputColumns[] = {"ok", "apex_height_m", "conversion", "takeoff_time_s",
                                      "peak_ground_force_N", "ground_impulse_Ns", "failure"};

std::vector<std::string> expected_header(const Study& study) {
    std::vector<std::string> header = {"index"};
    for (const StudyParameter& p : study.parameters) header.push_back(p.name);
    for (const char* c : kOutputColumns) header.emplace_back(c);
    return header;
}

}  // namespace

void write_rows(const std::string& path, const Study& study, const std::vector<StudyRow>& rows) {
    write_rows(path, study, rows, 0, 0);
}

void write_rows(const std::string& path, const Study& study, const std::vector<StudyRow>& rows,
                int shard, int shards) {
    std::ostringstream out;
    out << "# name: " << study.name << "\n# study: " << study.document.dump()
        << "\n# rows: " << study_design(study).rows() << "\n";
    if (shards > 0) out << "# shard: " << shard + 1 << "/" << shards << "\n";
    const std::vector<std::string> header = expected_header(study);
    for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << csv_field(header[i]);
    out << "\n";
    char number[40];
    for (const StudyRow& r : rows) {
        out << r.index;
        for (Eigen::Index i = 0; i < r.values.size(); ++i) {
            std::snprintf(number, sizeof number, ",%.17g", r.values(i));
            out << number;
        }
        const StudyOutputs& o = r.outputs;
        out << "," << (o.ok ? 1 : 0);
        for (double v : {o.apex_height_m, o.conversion, o.takeoff_time_s, o.peak_ground_force_N, o.ground_impulse_Ns}) {
            std::snprintf(number, sizeof number, ",%.17g", v);
            out << number;
        }
        // One line, one field: the reasons never hold the separators.
        std::string failure = o.failure;
        for (char& c : failure)
            if (c == ',' || c == '\n' || c == '\r') c = ';';
            else if (c == '"') c = '\'';
        out << "," << failure << "\n";
    }
    write_file_atomically(path, out.str());  // a results file is whole or absent
}

namespace {

// A shard file's header line against the study's header.
void check_shard_header(const CsvRow& header_row, const std::vector<std::string>& header,
                        const std::string& path) {
    const std::vector<std::string>& got = header_row.fields;
    for (std::size_t c = 0; c < std::max(got.size(), header.size()); ++c) {
        const std::string g = c < got.size() ? trim_blanks(got[c]) : "(nothing)";
        const std::string w = c < header.size() ? header[c] : "(nothing)";
        if (g != w)
            throw InputError(path + ":" + std::to_string(header_row.line) + ": column " + std::to_string(c + 1) +
                             " is '" + g + "', expected '" + w + "' (the header of this study)");
    }
}

// The part of a shard file: I of N (1 <= I <= N); {0, 0} for a file without a part line.
struct ShardPart {
    int shard = 0, count = 0;
};

// One row of a shard file, checked against the design (and the part it belongs to).
StudyRow parse_shard_row(const CsvRow& line, const std::string& path, const std::vector<std::string>& header,
                         const Eigen::MatrixXd& design, std::size_t k, const ShardPart& part) {
    const bool has_shard = part.count > 0;
    const int shard = part.shard, count = part.count;
    const std::string where = path + ":" + std::to_string(line.line);
    if (line.comment) throw InputError(where + ": a comment line among the rows");
    const std::vector<std::string>& f = line.fields;
    if (f.size() != header.size())
        throw InputError(where + ": " + std::to_string(f.size()) + " fields, the header has " +
                         std::to_string(header.size()) + " (a short or cut row)");
    auto number = [&](std::size_t c) {
        const auto v = parse_finite_number(f[c]);
        if (!v) throw InputError(where + ": column " + header[c] + ": '" + f[c] + "' is not a finite number");
        return *v;
    };
    StudyRow r;
    const double index = number(0);
    if (index != std::floor(index) || index < 0 || index >= static_cast<double>(design.rows()))
        throw InputError(where + ": index " + f[0] + " is not a row of the design (0 to " +
                         std::to_string(design.rows() - 1) + ")");
    r.index = static_cast<long>(index);
    if (has_shard && r.index % count != shard - 1)
        throw InputError(where + ": row " + f[0] + " does not belong to part " + std::to_string(shard) +
                         " of " + std::to_string(count) + " (rows r with r mod N = I - 1)");
    r.values.resize(static_cast<Eigen::Index>(k));
    for (std::size_t i = 0; i < k; ++i) {
        r.values(static_cast<Eigen::Index>(i)) = number(1 + i);
        if (r.values(static_cast<Eigen::Index>(i)) != design(r.index, static_cast<Eigen::Index>(i)))
            throw InputError(where + ": column " + header[1 + i] + ": " + f[1 + i] +
                             " is not the design's value for row " + f[0] + " (" +
                             JsonReader::readable(design(r.index, static_cast<Eigen::Index>(i))) + ")");
    }
    const std::string ok = trim_blanks(f[1 + k]);
    if (ok != "0" && ok != "1") throw InputError(where + ": column ok: '" + ok + "' is not 0 or 1");
    r.outputs.ok = ok == "1";
    r.outputs.apex_height_m = number(2 + k);
    r.outputs.conversion = number(3 + k);
    r.outputs.takeoff_time_s = number(4 + k);
    r.outputs.peak_ground_force_N = number(5 + k);
    r.outputs.ground_impulse_Ns = number(6 + k);
    r.outputs.failure = f[7 + k];
    if (r.outputs.ok && !(r.outputs.apex_height_m > 0))
        throw InputError(where + ": column apex_height_m: a run marked ok needs a positive height");
    if (!r.outputs.ok && r.outputs.failure.empty())
        throw InputError(where + ": a failed run (ok 0) without its reason");
    return r;
}

}  // namespace

std::vector<StudyRow> merge_rows(const std::vector<std::string>& paths, Study& study) {
    if (paths.empty()) throw InputError("merge: no files");
    std::map<long, StudyRow> rows;
    std::map<int, std::string> shard_files;  // shard number -> its file
    std::string document;
    Eigen::MatrixXd design;
    std::vector<std::string> header;
    int shards = 0;
    for (const std::string& path : paths) {
        const std::string text = read_text_file(path, "shard CSV");
        // A copy cut short ends inside a line: every line a writer finishes ends with a newline.
        if (!text.empty() && text.back() != '\n')
            throw InputError(path + ": the last line is cut off (no line end): an incomplete copy");
        const std::vector<CsvRow> lines = parse_csv(text, path, kMaxStudyRows + 1, "the limit of runs of a study");
        auto comment = [&](std::size_t i, const char* prefix) -> std::string {
            if (i >= lines.size() || !lines[i].comment || lines[i].text.rfind(prefix, 0) != 0)
                throw InputError(path + ":" + std::to_string(i + 1) + ": expected a line '" + prefix +
                                 "...': not a ringjump sensitivity file (or not whole)");
            return lines[i].text.substr(std::strlen(prefix));
        };
        const std::string name = comment(0, "# name: ");
        const std::string this_document = comment(1, "# study: ");
        const std::string rows_text = comment(2, "# rows: ");
        // Files of the three-argument write_rows hold no part line: their rows are checked
        // against the design but not against a part.
        const bool has_shard = lines.size() > 3 && lines[3].comment && lines[3].text.rfind("# shard: ", 0) == 0;
        const std::string shard_text = has_shard ? comment(3, "# shard: ") : "";
        const std::size_t header_line = has_shard ? 4 : 3;
        if (document.empty()) {
            if (!is_plain_name(name))
                throw InputError(path + ":1: the study's name '" + name +
                                 "' must be letters, digits, '-', '_' or '.' (it names the output files)");
            document = this_document;
            study = parse_study(parse_json_strict(document, path + ":2"), name);
            design = study_design(study);
            header = expected_header(study);
        } else if (this_document != document || name != study.name) {
            throw InputError(path + ": a part of another study (its study line differs from '" + paths[0] + "')");
        }
        const auto total = parse_finite_number(rows_text);
        if (!total || *total != static_cast<double>(design.rows()))
            throw InputError(path + ":3: '# rows: " + rows_text + "', but the study's design has " +
                             std::to_string(design.rows()) + " rows");
        int shard = 0, count = 0;
        if (has_shard) {
            const auto slash = shard_text.find('/');
            const auto i = slash == std::string::npos ? std::nullopt : parse_finite_number(shard_text.substr(0, slash));
            const auto n = slash == std::string::npos ? std::nullopt : parse_finite_number(shard_text.substr(slash + 1));
            if (!i || !n || *i != std::floor(*i) || *n != std::floor(*n) || *n < 1 || *i < 1 || *i > *n ||
                *n > static_cast<double>(design.rows()) + 1)
                throw InputError(path + ":4: '# shard: " + shard_text + "' is not I/N with 1 <= I <= N");
            shard = static_cast<int>(*i);
            count = static_cast<int>(*n);
        }
        if (has_shard) {
            if (shards == 0) shards = count;
            else if (count != shards)
                throw InputError(path + ":4: part " + shard_text + ", but another file is a part of " +
                                 std::to_string(shards));
            if (const auto [it, fresh] = shard_files.emplace(shard, path); !fresh)
                throw InputError(path + ": part " + std::to_string(shard) + " of " + std::to_string(shards) +
                                 " again (also '" + it->second + "')");
        }
        if (lines.size() <= header_line || lines[header_line].comment)
            throw InputError(path + ":" + std::to_string(header_line + 1) + ": expected the header line");
        check_shard_header(lines[header_line], header, path);
        const std::size_t k = study.parameters.size();
        for (std::size_t l = header_line + 1; l < lines.size(); ++l) {
            const StudyRow r = parse_shard_row(lines[l], path, header, design, k, {shard, count});
            if (!rows.emplace(r.index, r).second)
                throw InputError(path + ":" + std::to_string(lines[l].line) + ": row " + std::to_string(r.index) + " is in two parts");
        }
    }
    if (static_cast<long>(rows.size()) != design.rows()) {
        long first_missing = 0;
        while (rows.count(first_missing)) ++first_missing;
        throw InputError("merge: " + std::to_string(rows.size()) + " of " + std::to_string(design.rows()) +
                         " rows; a part is missing (row " + std::to_string(first_missing) +
                         (shards > 0 ? ", part " + std::to_string(first_missing % shards + 1) + " of " +
                                           std::to_string(shards) : std::string()) + ")");
    }
    std::vector<StudyRow> out;
    for (auto& [index, row] : rows) out.push_back(row);
    return out;
}

void require_some_run(const std::vector<StudyRow>& rows, const std::string& what) {
    if (rows.empty()) return;
    bool all_unstable = true;
    for (const StudyRow& r : rows) {
        if (r.outputs.ok) return;
        all_unstable = all_unstable && r.outputs.failure.rfind("unstable", 0) == 0;
    }
    const std::string message = what + ": all " + std::to_string(rows.size()) +
                                " runs failed; the first: row " + std::to_string(rows[0].index) +
                                ": " + rows[0].outputs.failure;
    if (all_unstable) throw UnstableError(message);
    throw InputError(message);
}

Json analyse(const Study& study, const std::vector<StudyRow>& rows) {
    const int k = static_cast<int>(study.parameters.size());
    Json j;
    j["made_by"] = "ringjump sensitivity (" + provenance() + ")";
    j["study"] = study.name;
    j["method"] = study.method;
    j["shape"] = study.shape;
    // the base step (a dt_s parameter varies it); null: each point's default step
    j["dt_s"] = study.dt_s ? Json(*study.dt_s) : Json(nullptr);
    j["parameters"] = Json::array();
    for (const StudyParameter& p : study.parameters) j["parameters"].push_back(p.name);
    j["names"] = j["parameters"];  // as SALib's results carry them
    std::vector<double> heights, forces;
    Json failures = Json::array();
    for (const StudyRow& r : rows) {
        if (r.outputs.ok) {
            heights.push_back(r.outputs.apex_height_m);
            forces.push_back(r.outputs.peak_ground_force_N);
        } else {
            failures.push_back({{"row", r.index}, {"values", vector_json(r.values)}, {"why", r.outputs.failure}});
        }
    }
    j["runs"] = rows.size();
    j["failed_runs"] = failures;
    // The paper's remark: does the largest ground force govern the height? Across the runs.
    j["peak_force_height_correlation"] = pearson(forces, heights);
    if (study.method == "sweep") {
        Json sweeps = Json::array();
        for (int p = 0; p < k; ++p) {
            Json s = {{"parameter", study.parameters[p].name}, {"values", Json::array()},
                      {"apex_height_m", Json::array()}, {"peak_ground_force_N", Json::array()},
                      {"conversion", Json::array()}};
            std::vector<double> h, f;
            for (int g = 0; g < study.points; ++g) {
                const StudyRow& r = rows[p * study.points + g];
                s["values"].push_back(r.values(p));
                s["apex_height_m"].push_back(r.outputs.ok ? Json(r.outputs.apex_height_m) : Json(nullptr));
                s["peak_ground_force_N"].push_back(r.outputs.ok ? Json(r.outputs.peak_ground_force_N) : Json(nullptr));
                s["conversion"].push_back(r.outputs.ok ? Json(r.outputs.conversion) : Json(nullptr));
                if (r.outputs.ok) h.push_back(r.outputs.apex_height_m), f.push_back(r.outputs.peak_ground_force_N);
            }
            s["peak_force_height_correlation"] = pearson(f, h);
            sweeps.push_back(s);
        }
        j["sweeps"] = sweeps;
        return j;
    }
    for (const StudyRow& r : rows)
        if (!r.outputs.ok)
            throw InputError("row " + std::to_string(r.index) + " failed (" + r.outputs.failure +
                             "): a " + study.method + " study needs every run; narrow the ranges");
    if (study.method == "local") {
        Json steps = Json::array();
        const double h0 = rows[0].outputs.apex_height_m;
        j["base_apex_height_m"] = h0;
        int r = 1;
        for (double h : study.relative_steps) {
            Json e = {{"relative_step", h}, {"elasticity", Json::object()}};
            for (int p = 0; p < k; ++p) {
                const double up = rows[r].outputs.apex_height_m, down = rows[r + 1].outputs.apex_height_m;
                e["elasticity"][study.parameters[p].name] = std::log(up / down) / (2 * std::log1p(h));
                r += 2;
            }
            steps.push_back(e);
        }
        j["elasticities"] = steps;
        return j;
    }
    Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) y(static_cast<Eigen::Index>(i)) = rows[i].outputs.apex_height_m;
    if (study.method == "morris") {
        const Eigen::MatrixXd unit = study.design_file.empty()
                                         ? morris_design(k, study.trajectories, study.levels, study.seed)
                                         : imported_unit_design(study);
        const MorrisIndices m = morris_indices(unit, y, k, study.trajectories, study.bootstrap, study.seed);
        // SALib's names; in metres of apex height per whole range of the parameter.
        j["mu"] = vector_json(m.mu);
        j["mu_star"] = vector_json(m.mu_star);
        j["sigma"] = vector_json(m.sigma);
        j["mu_star_conf"] = vector_json(m.mu_star_conf);
        return j;
    }
    const SobolIndices s = sobol_indices(y, k, study.base_samples, study.bootstrap, study.seed, 0.95,
                                         study.second_order);
    // SALib's names and shapes (S2 and S2_conf k x k, null where SALib has NaN), and the
    // percentile intervals besides.
    j["S1"] = vector_json(s.S1);
    j["S1_conf"] = vector_json(s.S1_conf);
    j["S1_low"] = vector_json(s.S1_low);
    j["S1_high"] = vector_json(s.S1_high);
    j["ST"] = vector_json(s.ST);
    j["ST_conf"] = vector_json(s.ST_conf);
    j["ST_low"] = vector_json(s.ST_low);
    j["ST_high"] = vector_json(s.ST_high);
    if (study.second_order) {
        j["S2"] = matrix_json(s.S2);
        j["S2_conf"] = matrix_json(s.S2_conf);
        j["S2_low"] = matrix_json(s.S2_low);
        j["S2_high"] = matrix_json(s.S2_high);
    }
    j["mean_apex_height_m"] = s.mean;
    j["std_apex_height_m"] = std::sqrt(s.variance);
    return j;
}

}  // namespace ringjump::optim
