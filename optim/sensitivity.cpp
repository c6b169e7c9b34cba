#include "sensitivity.hpp"

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "errors.hpp"
#include "json_reader.hpp"
#include "objective.hpp"
#include "problem.hpp"
#include "sensitivity_methods.hpp"
#include "shapes.hpp"
#include "simulate.hpp"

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

}  // namespace

Study parse_study(const Json& document, const std::string& where) {
    const JsonReader read{where};
    if (!document.is_object()) read.fail("(top)", "expected an object");
    Study s;
    s.document = document;
    s.name = std::filesystem::path(where).stem().string();
    if (document.contains("method")) s.method = read.text(document.at("method"), "method");
    for (const auto& [key, value] : document.items()) {
        if (key == "description") s.description = read.text(value, key);
        else if (key == "shape") s.shape = read.text(value, key);
        else if (key == "level") s.level = static_cast<int>(read.whole(value, key));
        else if (key == "stored_energy_J") s.stored_energy_J = read.number(value, key);
        else if (key == "particles") s.particles = static_cast<int>(read.whole(value, key));
        else if (key == "dt_s") s.dt_s = read.number(value, key);
        else if (key == "method") s.method = read.text(value, key);
        else if (key == "points") s.points = static_cast<int>(read.whole(value, key));
        else if (key == "relative_steps") s.relative_steps = read.numbers(value, key);
        else if (key == "trajectories") s.trajectories = static_cast<int>(read.whole(value, key));
        else if (key == "levels") s.levels = static_cast<int>(read.whole(value, key));
        else if (key == "base_samples") s.base_samples = static_cast<int>(read.whole(value, key));
        else if (key == "bootstrap") s.bootstrap = static_cast<int>(read.whole(value, key));
        else if (key == "seed") s.seed = static_cast<std::uint64_t>(read.whole(value, key));
        else if (key == "parameters") {
            if (!value.is_array() || value.empty()) read.fail(key, "expected a non-empty array");
            for (std::size_t i = 0; i < value.size(); ++i) {
                const std::string path = "parameters[" + std::to_string(i) + "]";
                StudyParameter p;
                p.name = read.text(read.member(value[i], path, "name"), path + ".name");
                // A local study steps about the scene's own values: it needs no range.
                const bool ranged = s.method != "local";
                p.lower = ranged ? read.number(read.member(value[i], path, "lower"), path + ".lower") : 0;
                p.upper = ranged ? read.number(read.member(value[i], path, "upper"), path + ".upper") : 1;
                if (value[i].contains("log")) {
                    if (!value[i]["log"].is_boolean()) read.fail(path + ".log", "expected true or false");
                    p.log_scale = value[i]["log"].get<bool>();
                }
                if (!(p.lower < p.upper)) read.fail(path, "lower must be below upper");
                if (p.log_scale && !(p.lower > 0)) read.fail(path, "a log range needs lower > 0");
                s.parameters.push_back(p);
            }
        } else read.fail(key, "unknown key");
    }
    if (s.parameters.empty()) read.fail("(top)", "missing key 'parameters'");
    if (s.method != "sweep" && s.method != "local" && s.method != "morris" && s.method != "sobol")
        read.fail("method", "'" + s.method + "' is not sweep, local, morris or sobol");
    if (s.level && s.stored_energy_J) read.fail("(top)", "give a level or a stored_energy_J, not both");
    if (s.points < 2) read.fail("points", "at least 2");
    if (s.base_samples < 2) read.fail("base_samples", "at least 2");
    if (s.trajectories < 2) read.fail("trajectories", "at least 2");
    try {  // read once: every run of the study starts from it
        s.shape_problem = is_preset(s.shape) ? preset_problem(s.shape) : load_shape_problem(s.shape);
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
                read.fail("parameters[" + std::to_string(i) + "]", "a local elasticity needs a positive base value");
    } catch (const InputError& e) {
        if (std::string(e.what()).rfind(where, 0) == 0) throw;
        read.fail("parameters", e.what());
    }
    return s;
}

Study load_study(const std::string& name_or_path) {
    if (!std::filesystem::exists(name_or_path)) {
        const char* text = embedded_problem_text(name_or_path);
        if (!text || name_or_path.rfind("study-", 0) != 0)
            throw InputError("study '" + name_or_path + "': no such file or embedded study "
                             "(embedded: problems/study-*.json)");
        return parse_study(Json::parse(text), name_or_path);
    }
    return parse_study(read_json_file(name_or_path), name_or_path);
}

Eigen::VectorXd base_values(const Study& study) {
    const PhysicalConstants constants;
    const ShapeProblem& shape = study.shape_problem;
    Eigen::VectorXd base(static_cast<Eigen::Index>(study.parameters.size()));
    for (std::size_t i = 0; i < study.parameters.size(); ++i) {
        const std::string& name = study.parameters[i].name;
        const auto k = static_cast<Eigen::Index>(i);
        if (is_constant_name(name)) base(k) = constant_value(constants, name);
        else if (name == "dt_s") base(k) = study.dt_s;
        else if (name == "particles") base(k) = study.particles;
        else base(k) = profile_parameter(shape.spec.profile, name);  // InputError if unknown
    }
    return base;
}

Eigen::MatrixXd study_design(const Study& study) {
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
                                     : saltelli_design(k, study.base_samples, study.seed);
    Eigen::MatrixXd d(unit.rows(), k);
    for (Eigen::Index r = 0; r < unit.rows(); ++r)
        d.row(r) = unit_to_values(study, unit.row(r).transpose()).transpose();
    return d;
}

StudyOutputs run_point(const Study& study, const Eigen::VectorXd& values) {
    StudyOutputs out;
    try {
        PhysicalConstants constants;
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

std::vector<StudyRow> run_shard(const Study& study, int shard, int shards, bool progress) {
    if (shards < 1 || shard < 0 || shard >= shards)
        throw InputError("shard " + std::to_string(shard + 1) + "/" + std::to_string(shards) +
                         ": give I/N with 1 <= I <= N");
    const Eigen::MatrixXd design = study_design(study);
    std::vector<StudyRow> rows;
    for (Eigen::Index r = shard; r < design.rows(); r += shards)
        rows.push_back({static_cast<long>(r), design.row(r).transpose(), {}});
    const int count = static_cast<int>(rows.size());
    std::atomic<int> done = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double last = -1;
    const bool tty = isatty(fileno(stderr));
#pragma omp parallel for schedule(dynamic)
    for (int i = 0; i < count; ++i) {
        rows[i].outputs = run_point(study, rows[i].values);
        const int now = ++done;
        if (progress) {
#pragma omp critical(study_progress)
            {
                const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                if (t - last > (tty ? 0.25 : 10.0) || now == count) {
                    last = t;
                    std::fprintf(stderr, "%ssensitivity [%-24.*s] %d/%d runs, %.0f s, ETA %.0f s%s",
                                 tty ? "\r" : "", 24 * now / count, "########################",
                                 now, count, t, t * (count - now) / now, tty ? "   " : "\n");
                    if (tty && now == count) std::fputc('\n', stderr);
                }
            }
        }
    }
    return rows;
}

void write_rows(const std::string& path, const Study& study, const std::vector<StudyRow>& rows) {
    if (const auto dir = std::filesystem::path(path).parent_path(); !dir.empty())
        std::filesystem::create_directories(dir);
    const std::string temporary = path + ".part";
    {
        std::ofstream out(temporary);
        if (!out) throw InputError("cannot write '" + temporary + "'");
        out << "# name: " << study.name << "\n# study: " << study.document.dump()
            << "\n# rows: " << study_design(study).rows() << "\nindex";
        for (const StudyParameter& p : study.parameters) out << "," << p.name;
        out << ",ok,apex_height_m,conversion,takeoff_time_s,peak_ground_force_N,ground_impulse_Ns,failure\n";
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
            std::string failure = o.failure;
            for (char& c : failure)
                if (c == ',' || c == '\n') c = ';';
            out << "," << failure << "\n";
        }
    }
    std::filesystem::rename(temporary, path);  // a results file is whole or absent
}

std::vector<StudyRow> merge_rows(const std::vector<std::string>& paths, Study& study) {
    if (paths.empty()) throw InputError("merge: no files");
    std::map<long, StudyRow> rows;
    std::string document, name;
    long expected = -1;
    for (const std::string& path : paths) {
        std::ifstream in(path);
        if (!in) throw InputError("merge: cannot open '" + path + "'");
        std::string line, header, name_line;
        std::getline(in, name_line);
        std::getline(in, line);
        if (name_line.rfind("# name: ", 0) != 0 || line.rfind("# study: ", 0) != 0)
            throw InputError(path + ":1: not a ringjump sensitivity file");
        name = name_line.substr(8);
        const std::string this_document = line.substr(9);
        if (document.empty()) document = this_document;
        else if (this_document != document)
            throw InputError(path + ": a part of another study (its first line differs from '" + paths[0] + "')");
        std::getline(in, line);
        long total = -1;
        try {
            if (line.rfind("# rows: ", 0) != 0) throw std::invalid_argument("no rows line");
            total = std::stol(line.substr(8));
        } catch (const std::logic_error&) {  // stol's invalid_argument, out_of_range
            throw InputError(path + ":3: expected '# rows: N', found '" + line + "'");
        }
        if (expected >= 0 && total != expected) throw InputError(path + ": another number of rows");
        expected = total;
        std::getline(in, header);
        int number = 4;
        while (std::getline(in, line)) {
            ++number;
            std::stringstream fields(line);
            std::string field;
            std::vector<std::string> f;
            while (std::getline(fields, field, ',')) f.push_back(field);
            try {
                StudyRow r;
                r.index = std::stol(f.at(0));
                // index, a value per parameter (at least one), ok, five outputs, failure (the
                // last may be empty): a shorter row is cut off.
                const std::size_t count = f.size() + (line.back() == ',' ? 1 : 0);
                if (count < 9) throw std::invalid_argument("short row");
                const std::size_t k = count - 8;
                r.values.resize(static_cast<Eigen::Index>(k));
                for (std::size_t i = 0; i < k; ++i) r.values(static_cast<Eigen::Index>(i)) = std::stod(f.at(1 + i));
                r.outputs.ok = f.at(1 + k) == "1";
                r.outputs.apex_height_m = std::stod(f.at(2 + k));
                r.outputs.conversion = std::stod(f.at(3 + k));
                r.outputs.takeoff_time_s = std::stod(f.at(4 + k));
                r.outputs.peak_ground_force_N = std::stod(f.at(5 + k));
                r.outputs.ground_impulse_Ns = std::stod(f.at(6 + k));
                r.outputs.failure = f.size() > 7 + k ? f.at(7 + k) : "";
                if (!rows.emplace(r.index, r).second)
                    throw InputError(path + ":" + std::to_string(number) + ": row " + std::to_string(r.index) + " is in two parts");
            } catch (const std::logic_error&) {
                throw InputError(path + ":" + std::to_string(number) + ": malformed row");
            }
        }
    }
    Json study_document;
    try {
        study_document = Json::parse(document);
    } catch (const Json::exception& e) {
        throw InputError(paths[0] + ":2: the study is not valid JSON: " + e.what());
    }
    study = parse_study(study_document, name);
    // The analysis indexes the rows by the design's layout and each row's values by parameter:
    // rows of another count or width would be read out of bounds.
    const long k = static_cast<long>(study.parameters.size());
    const long design_rows =
        study.method == "sweep"   ? k * study.points
        : study.method == "local" ? 1 + 2 * k * static_cast<long>(study.relative_steps.size())
        : study.method == "morris" ? static_cast<long>(study.trajectories) * (k + 1)
                                   : static_cast<long>(study.base_samples) * (k + 2);
    if (expected != design_rows)
        throw InputError(paths[0] + ":3: " + std::to_string(expected) + " rows, but the study's " +
                         "design has " + std::to_string(design_rows));
    for (const auto& [index, row] : rows) {
        if (index < 0 || index >= expected)
            throw InputError("merge: row " + std::to_string(index) + " is outside the study's " +
                             std::to_string(expected) + " rows");
        if (row.values.size() != k)
            throw InputError("merge: row " + std::to_string(index) + " has " +
                             std::to_string(row.values.size()) + " values for " + std::to_string(k) +
                             " parameters");
    }
    if (static_cast<long>(rows.size()) != expected)
        throw InputError("merge: " + std::to_string(rows.size()) + " of " + std::to_string(expected) +
                         " rows; a part is missing");
    std::vector<StudyRow> out;
    for (auto& [index, row] : rows) out.push_back(row);
    return out;
}

Json analyse(const Study& study, const std::vector<StudyRow>& rows) {
    const int k = static_cast<int>(study.parameters.size());
    Json j;
    j["study"] = study.name;
    j["method"] = study.method;
    j["shape"] = study.shape;
    j["dt_s"] = study.dt_s;  // the base step (a dt_s parameter varies it)
    j["parameters"] = Json::array();
    for (const StudyParameter& p : study.parameters) j["parameters"].push_back(p.name);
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
        Eigen::MatrixXd unit = morris_design(k, study.trajectories, study.levels, study.seed);
        const MorrisIndices m = morris_indices(unit, y, k, study.trajectories);
        j["mu_m"] = vector_json(m.mu);
        j["mu_star_m"] = vector_json(m.mu_star);
        j["sigma_m"] = vector_json(m.sigma);
        return j;
    }
    const SobolIndices s = sobol_indices(y, k, study.base_samples, study.bootstrap, study.seed);
    j["S1"] = vector_json(s.S1);
    j["S1_low"] = vector_json(s.S1_low);
    j["S1_high"] = vector_json(s.S1_high);
    j["ST"] = vector_json(s.ST);
    j["ST_low"] = vector_json(s.ST_low);
    j["ST_high"] = vector_json(s.ST_high);
    j["mean_apex_height_m"] = s.mean;
    j["std_apex_height_m"] = std::sqrt(s.variance);
    return j;
}

}  // namespace ringjump::optim
