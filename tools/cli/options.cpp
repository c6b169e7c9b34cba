// The command line's shared parts (options.hpp): options several subcommands take, and callbacks.

#include "options.hpp"

#include <charconv>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <utility>

#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/model.hpp>

namespace ringjump::commands {

namespace {

int ran_code = 0;

// "a:b:c" as `count` numbers, or InputError saying the form.
std::vector<double> fields(const char* flag, const std::string& text, std::size_t count, const char* form) {
    std::vector<double> out;
    std::size_t start = 0;
    while (true) {
        const std::size_t end = text.find(':', start);
        const std::string item = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
        const std::optional<double> value = ringjump::parse_finite_number(item);
        if (!value)
            throw ringjump::InputError(std::string(flag) + " " + text + ": '" + item +
                                       "' is not a number (expected " + form + ")");
        out.push_back(*value);
        if (end == std::string::npos) break;
        start = end + 1;
    }
    if (out.size() != count)
        throw ringjump::InputError(std::string(flag) + " " + text + ": expected " + form + ", " +
                                   std::to_string(count) + " numbers separated by ':'");
    return out;
}

}  // namespace

void on_run(CLI::App& command, std::function<int()> run) {
    command.callback([run = std::move(run)] { ran_code = run(); });
}

int exit_code() { return ran_code; }

CLI::Validator seed_range(std::uint64_t max) {
    return CLI::Validator(
        [max](std::string& text) -> std::string {
            const std::string range = "a seed is a whole number from 0 to " + std::to_string(max);
            if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
                return range + ", not '" + text + "'";
            std::uint64_t value = 0;
            const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
            if (error != std::errc() || end != text.data() + text.size() || value > max)
                return range + ", not " + text;
            return "";
        },
        "SEED", "seed_range");
}

void examples(CLI::App& command, std::initializer_list<const char*> lines) {
    std::string text = "Examples:";
    for (const char* line : lines) text.append("\n  ringjump ").append(line);
    command.footer(text);
}

void add_constants_file(CLI::App& command, std::string& file) {
    command.add_option("--constants", file, "a constants file (calibrate --save, or by hand)");
}

std::shared_ptr<RingOptions> add_constants_file_and_ring(CLI::App& command, std::string& file) {
    add_constants_file(command, file);
    auto ring = std::make_shared<RingOptions>();
    ring->add_to(command);
    return ring;
}

void add_outline_options(CLI::App& command, SceneRequest& scene) {
    command.add_flag("--resample", scene.resample,
                     "take a .csv shape as an outline: any closed trace of 8 or more points, any "
                     "spacing, either direction; N particles (--particles, default 64) at equal arc "
                     "length, scaled to the circumference pi d if within 2 %");
    command.add_option("--units", scene.units, "units of a .csv shape's coordinates")
        ->check(CLI::IsMember({"m", "mm"}))
        ->capture_default_str();
    command.add_option("--smooth", scene.smooth_m,
                       "with --resample: smooth a noisy trace over arc length with a Gaussian of this "
                       "width (standard deviation) [m], before scaling and resampling");
}

void add_scene_options(CLI::App& command, SceneRequest& scene) {
    command.add_option("--energy", scene.energy_J, "stored energy above the circle [J]");
    command.add_option("--level", scene.level, "the paper's energy level 1, 2 or 3");
    command.add_option("--particles", scene.particles, "particle count N");
    add_outline_options(command, scene);
}

void ConstantOptions::add_to(CLI::App& app) {
    add_file_to(app);
    for (const UserConstant& row : user_constants()) {
        std::ostringstream help;
        help << row.description;
        if (*row.unit) help << " [" << row.unit << "]";
        help << " (" << std::setprecision(4) << row.default_value() << ")";
        app.add_option(row.flag(), given[row.name], help.str());
    }
}

void ConstantOptions::add_file_to(CLI::App& app) {
    app.add_option("--constants", file, "a constants file (calibrate --save, or by hand); explicit flags win");
}

ConstantsChoice ConstantOptions::choice() const {
    ConstantsChoice c;
    c.file = file;
    for (const auto& [name, value] : given)
        if (value) c.flags[name] = *value;
    return c;
}

void RingOptions::add_to(CLI::App& app) {
    app.add_option("--ring", ring,
                   "the ring: a preset (paper), an example (ring-stainless-150mm, ring-paper-servo-battery) "
                   "or a ring file (.json, or any file with a \"ring\" section); the parts below win");
    app.add_option("--diameter", parts.diameter_m, "ring diameter [m] (paper 0.1)");
    app.add_option("--mass", parts.mass_kg, "ring mass [kg] (paper 0.0046)");
    app.add_option("--flexural-rigidity", parts.flexural_rigidity_Nm2,
                   "R_flex = E I of the strip [N m^2] (paper 6.95e-4)");
    app.add_option("--youngs-modulus", parts.youngs_modulus_Pa,
                   "instead of R_flex, with --width and --thickness: E [Pa] (R_flex = E w t^3 / 12)");
    app.add_option("--width", parts.width_m, "strip width [m] (with --youngs-modulus)");
    app.add_option("--thickness", parts.thickness_m,
                   "strip thickness [m]: its surface strain and self-contact gap (paper 1.5e-4)");
    app.add_option("--yield-strain", parts.yield_strain, "the strain at which the strip yields (6.8e-3)");
    app.add_option("--yield-stress", parts.yield_stress_Pa,
                   "instead of the strain, with --youngs-modulus: the yield stress [Pa]");
    app.add_option("--segment", segments,
                   "a stretch unlike the strip, FROM:TO:RIGIDITY:MASS: arc positions (fractions of "
                   "the circumference from particle 0, counter-clockwise) and the factors on the "
                   "strip's rigidity and mass per length there (may be repeated; damping_factor in a ring file)");
    app.add_option("--payload", payloads,
                   "a point mass AT:KG at an arc position (a fraction of the circumference; may be repeated)");
}

RingDescription RingOptions::description() const {
    const RingDescription base = ring.empty() ? RingDescription{} : read_ring_argument(ring);
    RingDescription given = parts;
    if (!segments.empty()) {
        given.segments.emplace();
        for (const std::string& text : segments) {
            const std::vector<double> v = fields("--segment", text, 4, "FROM:TO:RIGIDITY:MASS");
            given.segments->push_back({v[0], v[1], v[2], 1.0, v[3]});
        }
    }
    if (!payloads.empty()) {
        given.payloads.emplace();
        for (const std::string& text : payloads) {
            const std::vector<double> v = fields("--payload", text, 2, "AT:KG");
            given.payloads->push_back({v[0], v[1]});
        }
    }
    return ring_over(base, given);
}

void ModelOptions::add_to(CLI::App& command) {
    constants.add_to(command);
    ring.add_to(command);
}

ConstantsChoice ModelOptions::choice(const std::string& shape) const {
    ConstantsChoice c = constants.choice();
    c.ring = ring.description();
    c.problem_ring = ring_of_shape(shape);
    return c;
}

}  // namespace ringjump::commands
