#include <ringjump/sim/io/constants_file.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>

#include <ringjump/sim/io/json_reader.hpp>

namespace ringjump {

using Json = nlohmann::json;

std::pair<std::string, bool> width_parameter(const std::string& parameter) {
    constexpr const char* suffix = ".width";
    if (parameter.size() > 6 && parameter.compare(parameter.size() - 6, 6, suffix) == 0)
        return {parameter.substr(0, parameter.size() - 6), true};
    return {"", false};
}

double file_value(const ConstantsFile& file, const std::string& parameter) {
    if (const auto [shape, is_width] = width_parameter(parameter); is_width) {
        const auto it = file.shape_widths.find(shape);
        if (it == file.shape_widths.end())
            throw InputError(file.source + ": posterior parameter " + parameter + " has no value in \"shapes\"");
        return it->second;
    }
    const auto it = file.constants.find(parameter);
    if (it == file.constants.end())
        throw InputError(file.source + ": posterior parameter " + parameter + " has no value in \"constants\"");
    return it->second;
}

namespace {

// A rigidity given both by a constants file's k_bend and by a ring is refused unless the two
// agree: neither silently beats the other, and the message says what to drop.
void refuse_two_rigidities(const ConstantsFile& file, const RingDescription& ring, const std::string& ring_source) {
    const auto k_bend = file.constants.find("k_bend");
    if (k_bend == file.constants.end()) return;
    if (!ring.flexural_rigidity_Nm2 && !ring.youngs_modulus_Pa && !ring.width_m) return;
    const double from_file = user_constant("k_bend").field_per_value * k_bend->second;
    const double from_ring = apply_ring(ring, {}, ring_source).flexural_rigidity_Nm2;
    if (std::abs(from_file - from_ring) <= 1e-9 * from_ring) return;
    throw InputError(file.source + ": constants.k_bend = " + JsonReader::readable(k_bend->second) +
                     " N m/rad (a flexural rigidity of " + JsonReader::readable(from_file) +
                     " N m^2) disagrees with the flexural rigidity of " + ring_source + ", " +
                     JsonReader::readable(from_ring) + " N m^2: they are one constant; drop the file's "
                     "k_bend or the ring's rigidity");
}

}  // namespace

PhysicalConstants apply_constants(const ConstantsFile& file, PhysicalConstants base) {
    if (!file.ring.empty()) base = apply_ring(file.ring, base, file.source + ": ring");
    for (const auto& [name, value] : file.constants) set_constant(base, name, value);
    if (const std::string problem = base.validate(); !problem.empty())
        throw InputError(file.source + ": non-physical constant: " + problem);
    return base;
}

ChosenConstants choose_constants(const std::string& path, const std::map<std::string, double>& overrides,
                                 const RingDescription& problem_ring, const RingDescription& given_ring) {
    ChosenConstants chosen;
    ConstantsFile file;
    if (!path.empty()) {
        file = read_constants_file(path);
        chosen.physical = apply_constants(file);
        chosen.shape_widths = file.shape_widths;
    }
    // A --k-bend flag replaces the file's k_bend, as every flag does; without one, the file's
    // k_bend and a ring's rigidity must agree.
    if (!path.empty() && !overrides.count("k_bend"))
        refuse_two_rigidities(file, ring_over(problem_ring, given_ring),
                              "the ring (--ring, --flexural-rigidity or the problem's \"ring\")");
    RingDescription given = given_ring;
    std::map<std::string, double> constants = overrides;
    if (const auto k_bend = constants.find("k_bend"); k_bend != constants.end()) {
        if (given.flexural_rigidity_Nm2 || given.youngs_modulus_Pa || given.width_m)
            throw InputError("k_bend and the ring's flexural rigidity are the same constant (R_flex = "
                             "k_bend x the paper's particle length): give one of them");
        given.flexural_rigidity_Nm2 = k_bend->second * kPaperEdge_m;
        constants.erase(k_bend);
    }
    const RingDescription ring = ring_over(problem_ring, given);
    if (!ring.empty()) chosen.physical = apply_ring(ring, chosen.physical, "the ring");
    for (const auto& [name, value] : constants) set_constant(chosen.physical, name, value);
    if (const std::string problem = chosen.physical.validate(); !problem.empty())
        throw InputError("non-physical constant: " + problem);
    return chosen;
}

ConstantsFile parse_constants_file(const Json& document, const std::string& where) {
    const JsonReader read{where};
    refuse_ring_keys_at_top(document, where);
    read.only_keys(document, "(top)", {"made_by", "description", "ring", "constants", "shapes", "posterior", "fit"});
    ConstantsFile file;
    file.source = where;
    if (document.contains("made_by")) file.made_by = read.text(document.at("made_by"), "made_by");
    if (document.contains("description")) (void)read.text(document.at("description"), "description");
    const Json& constants = read.object(read.member(document, "(top)", "constants"), "constants");
    for (const auto& [name, value] : constants.items()) {
        const std::string path = "constants." + name;
        if (!is_constant_name(name)) {
            std::string known;
            for (const std::string& n : constant_names()) known += (known.empty() ? "" : ", ") + n;
            read.fail(path, "unknown constant (known: " + known + ")");
        }
        const double x = read.number(value, path);
        if (!(x >= 0)) read.fail(path, JsonReader::readable(x) + " must not be negative");
        file.constants[name] = x;
    }
    if (document.contains("ring")) file.ring = parse_ring(document.at("ring"), where);
    refuse_two_rigidities(file, file.ring, "its own \"ring\"");
    PhysicalConstants physical = file.ring.empty() ? PhysicalConstants{} : apply_ring(file.ring, {}, where + ": ring");
    for (const auto& [name, value] : file.constants) set_constant(physical, name, value);
    if (const std::string problem = physical.validate(); !problem.empty())
        read.fail("constants", "non-physical constant: " + problem);
    if (document.contains("shapes")) {
        for (const auto& [shape, entry] : read.object(document.at("shapes"), "shapes").items()) {
            const std::string path = "shapes." + shape;
            read.only_keys(entry, path, {"width"});
            file.shape_widths[shape] = read.number_in(read.member(entry, path, "width"), path + ".width",
                                                      1e-3, 0.5, "a dent width is a fraction of the circumference, from 0.001 to 0.5");
        }
    }
    if (document.contains("posterior")) {
        const Json& p = document.at("posterior");
        read.only_keys(p, "posterior", {"parameters", "covariance_log"});
        Posterior posterior;
        const Json& names = read.array(read.member(p, "posterior", "parameters"), "posterior.parameters");
        for (std::size_t i = 0; i < names.size(); ++i) {
            const std::string path = "posterior.parameters[" + std::to_string(i) + "]";
            const std::string name = read.text(names[i], path);
            for (const std::string& seen : posterior.parameters)
                if (seen == name) read.fail(path, "'" + name + "' is listed twice");
            double value = 0;
            try {
                value = file_value(file, name);
            } catch (const InputError&) {
                read.fail(path, "'" + name + "' has no value in the file's \"constants\" or \"shapes\"");
            }
            if (!(value > 0)) read.fail(path, "'" + name + "' must be positive to have a log-normal posterior");
            posterior.parameters.push_back(name);
        }
        if (posterior.parameters.empty()) read.fail("posterior.parameters", "no parameters");
        const auto n = static_cast<Eigen::Index>(posterior.parameters.size());
        const Json& rows = read.array(read.member(p, "posterior", "covariance_log"), "posterior.covariance_log");
        if (static_cast<Eigen::Index>(rows.size()) != n)
            read.fail("posterior.covariance_log", std::to_string(rows.size()) + " rows for " +
                                                      std::to_string(n) + " parameters");
        posterior.covariance_log.resize(n, n);
        for (Eigen::Index a = 0; a < n; ++a) {
            const std::string path = "posterior.covariance_log[" + std::to_string(a) + "]";
            const std::vector<double> row = read.numbers(rows[static_cast<std::size_t>(a)], path);
            if (static_cast<Eigen::Index>(row.size()) != n)
                read.fail(path, std::to_string(row.size()) + " entries for " + std::to_string(n) + " parameters");
            for (Eigen::Index b = 0; b < n; ++b) posterior.covariance_log(a, b) = row[static_cast<std::size_t>(b)];
        }
        const Eigen::MatrixXd& c = posterior.covariance_log;
        const double scale = c.cwiseAbs().maxCoeff();
        if (!((c - c.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
            read.fail("posterior.covariance_log", "not symmetric");
        // ln p varies by more than a factor e^10 at one sigma: no physical posterior.
        if (c.diagonal().maxCoeff() > 100)
            read.fail("posterior.covariance_log", "a variance of ln p above 100 (a factor e^10 at one sigma)");
        const Eigen::VectorXd eigen = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(c).eigenvalues();
        if (eigen.minCoeff() < -1e-9 * std::max(scale, 1e-300))
            read.fail("posterior.covariance_log", "not positive semi-definite (an eigenvalue of " +
                                                      JsonReader::readable(eigen.minCoeff()) + ")");
        file.posterior = std::move(posterior);
    }
    if (document.contains("fit")) file.fit = read.object(document.at("fit"), "fit");
    return file;
}

ConstantsFile read_constants_file(const std::string& path) {
    return parse_constants_file(read_json_file(path), path);
}

nlohmann::ordered_json constants_file_json(const ConstantsFile& file) {
    nlohmann::ordered_json j;
    if (!file.made_by.empty()) j["made_by"] = file.made_by;
    if (!file.ring.empty()) j["ring"] = ring_json(file.ring);
    j["constants"] = nlohmann::ordered_json::object();
    for (const std::string& name : constant_names())
        if (const auto it = file.constants.find(name); it != file.constants.end()) j["constants"][name] = it->second;
    if (!file.shape_widths.empty())
        for (const auto& [shape, width] : file.shape_widths) j["shapes"][shape] = {{"width", width}};
    if (file.posterior) {
        nlohmann::ordered_json rows = nlohmann::ordered_json::array();
        const Eigen::MatrixXd& c = file.posterior->covariance_log;
        for (Eigen::Index a = 0; a < c.rows(); ++a) {
            nlohmann::ordered_json row = nlohmann::ordered_json::array();
            for (Eigen::Index b = 0; b < c.cols(); ++b) row.push_back(c(a, b));
            rows.push_back(row);
        }
        j["posterior"] = {{"parameters", file.posterior->parameters}, {"covariance_log", rows}};
    }
    if (!file.fit.is_null()) j["fit"] = file.fit;
    return j;
}

}  // namespace ringjump
