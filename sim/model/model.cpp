#include <ringjump/sim/model/model.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

namespace {

// Appends "name = value must be ..." to `out` when `ok` is false or the value is not finite.
void check(std::ostringstream& out, bool ok, const char* name, double value, const char* rule) {
    if (!ok || !std::isfinite(value)) {
        if (out.tellp() > 0) out << "; ";
        out << name << " = " << value << " must be " << rule;
    }
}

// A fraction of the circumference from particle 0: 1 is the whole way round, the same point as 0.
constexpr const char* kArcPosition =
    "an arc position from 0 up to, not including, 1 (a fraction of the circumference; 1 is the same point as 0)";

}  // namespace

std::string PhysicalConstants::validate() const {
    std::ostringstream out;
    check(out, diameter_m > 0, "diameter_m", diameter_m, "positive");
    check(out, mass_kg > 0, "mass_kg", mass_kg, "positive");
    for (const UserConstant& row : user_constants())
        check(out, row.valid(row.value(*this)), row.name, row.value(*this), row.rule().c_str());
    check(out, mu_kinetic <= mu_static, "mu_kinetic", mu_kinetic,
          "at most mu_static (kinetic friction cannot exceed static)");
    check(out, gravity_m_per_s2 > 0, "gravity_m_per_s2", gravity_m_per_s2, "positive");
    check(out, strip_thickness_m > 0 && strip_thickness_m < 0.1 * diameter_m, "thickness_m",
          strip_thickness_m, "positive and under a tenth of the diameter");
    check(out, yield_strain > 0, "yield_strain", yield_strain, "positive");
    for (std::size_t i = 0; i < segments.size(); ++i) {
        const RingSegment& s = segments[i];
        const std::string name = "segments[" + std::to_string(i) + "].";
        check(out, s.from >= 0 && s.from < 1, (name + "from").c_str(), s.from, kArcPosition);
        check(out, s.to >= 0 && s.to < 1, (name + "to").c_str(), s.to, kArcPosition);
        check(out, arc_length(s) > 0 && arc_length(s) < 1, (name + "to").c_str(), s.to,
              "an arc position other than from's, the ring round: a segment covers part of the "
              "ring (for the whole ring, give its own rigidity or mass)");
        check(out, s.rigidity_factor >= 1e-3 && s.rigidity_factor <= 1e4,
              (name + "rigidity_factor").c_str(), s.rigidity_factor, "from 1e-3 to 1e4");
        check(out, s.damping_factor >= 1e-3 && s.damping_factor <= 1e4,
              (name + "damping_factor").c_str(), s.damping_factor, "from 1e-3 to 1e4");
        check(out, s.mass_factor >= 1e-3 && s.mass_factor <= 1e4, (name + "mass_factor").c_str(),
              s.mass_factor, "from 1e-3 to 1e4");
        for (std::size_t j = 0; j < i; ++j)
            check(out, arc_overlap(segments[j], s.from, s.from + arc_length(s)) <= 1e-12,  // touching: rounding
                  (name + "from").c_str(), s.from,
                  ("outside segments[" + std::to_string(j) + "]: segments must not overlap").c_str());
    }
    for (std::size_t i = 0; i < payloads.size(); ++i) {
        const PointPayload& p = payloads[i];
        const std::string name = "payloads[" + std::to_string(i) + "].";
        check(out, p.at >= 0 && p.at < 1, (name + "at").c_str(), p.at, kArcPosition);
        check(out, p.mass_kg > 0 && p.mass_kg <= 1e3, (name + "mass_kg").c_str(), p.mass_kg,
              "positive, at most 1e3 kg");
    }
    return out.str();
}

double arc_length(const RingSegment& segment) {
    const double length = segment.to - segment.from;
    return length > 0 ? length : length + 1;
}

double arc_overlap(const RingSegment& segment, double a, double b) {
    // The segment as [from, from + length) and its copies one turn either side, against [a, b].
    const double from = segment.from, to = segment.from + arc_length(segment);
    double overlap = 0;
    for (int turn = -2; turn <= 2; ++turn)
        overlap += std::max(0.0, std::min(b, to + turn) - std::max(a, from + turn));
    return overlap;
}

PhysicalConstants with_paper_bending(PhysicalConstants constants, double k_bend_at_64,
                                     double b_bend_at_64) {
    constants.flexural_rigidity_Nm2 = k_bend_at_64 * kPaperEdge_m;
    constants.bend_damping_Nm2s = b_bend_at_64 * kPaperEdge_m;
    return constants;
}

const std::vector<UserConstant>& user_constants() {
    static const std::vector<UserConstant> table = {
        {"k_bend", "N m/rad", &PhysicalConstants::flexural_rigidity_Nm2, kPaperEdge_m, 0, true,
         "bending stiffness at N = 64 (R_flex / l)"},
        {"b_bend", "N m s/rad", &PhysicalConstants::bend_damping_Nm2s, kPaperEdge_m, 0, false,
         "bending damping at N = 64"},
        {"k_ground", "N/m", &PhysicalConstants::ground_stiffness_N_per_m, 1, 0, true,
         "ground stiffness per particle at N = 64"},
        {"b_ground", "N s/m", &PhysicalConstants::ground_damping_Ns_per_m, 1, 0, false,
         "ground damping per particle at N = 64"},
        {"mu_static", "", &PhysicalConstants::mu_static, 1, 0, false, "static friction coefficient"},
        {"mu_kinetic", "", &PhysicalConstants::mu_kinetic, 1, 0, false,
         "kinetic friction coefficient (at most mu_static)"},
    };
    return table;
}

std::string UserConstant::flag() const {
    std::string flag = std::string("--") + name;
    std::replace(flag.begin(), flag.end(), '_', '-');
    return flag;
}

std::string UserConstant::rule() const {
    if (minimum == 0) return minimum_open ? "positive" : "non-negative";
    std::ostringstream out;
    out << (minimum_open ? "above " : "at least ") << minimum;
    return out.str();
}

bool UserConstant::valid(double v) const {
    return std::isfinite(v) && (minimum_open ? v > minimum : v >= minimum);
}

const UserConstant& user_constant(const std::string& name) {
    for (const UserConstant& row : user_constants())
        if (name == row.name) return row;
    std::string known;
    for (const UserConstant& row : user_constants()) known += (known.empty() ? "" : ", ") + std::string(row.name);
    throw InputError("unknown constant '" + name + "' (" + known + ")");
}

const std::vector<std::string>& constant_names() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> out;
        for (const UserConstant& row : user_constants()) out.emplace_back(row.name);
        return out;
    }();
    return names;
}

bool is_constant_name(const std::string& name) {
    for (const UserConstant& row : user_constants())
        if (name == row.name) return true;
    return false;
}

double constant_value(const PhysicalConstants& c, const std::string& name) {
    return user_constant(name).value(c);
}

void set_constant(PhysicalConstants& c, const std::string& name, double value) {
    user_constant(name).set(c, value);
}

Model make_model(const PhysicalConstants& constants, int particles) {
    if (const std::string problem = constants.validate(); !problem.empty())
        throw InputError("non-physical constant: " + problem);
    if (particles < 8)
        throw InputError("particles = " + std::to_string(particles) +
                         ": a ring needs at least 8 particles");
    if (particles > kMaxParticles)
        throw InputError("particles = " + std::to_string(particles) + ": above the limit of " +
                         std::to_string(kMaxParticles) + " particles");
    Model model;
    model.constants = constants;
    model.particles = particles;
    model.circumference_m = kPi * constants.diameter_m;
    model.edge_length_m = model.circumference_m / particles;
    model.particle_mass_kg = constants.mass_kg / particles;
    model.k_bend = constants.flexural_rigidity_Nm2 / model.edge_length_m;
    model.b_bend = constants.bend_damping_Nm2s / model.edge_length_m;
    // l / kPaperEdge_m, written so that it is 64 / N to the last bit for the paper's ring.
    const double ground_scale = (64.0 / particles) * (constants.diameter_m / kPaperDiameter_m);
    model.k_ground = constants.ground_stiffness_N_per_m * ground_scale;
    model.b_ground = constants.ground_damping_Ns_per_m * ground_scale;
    model.rest_turning_rad = 2.0 * kPi / particles;
    describe_along_the_ring(model);
    return model;
}

void describe_along_the_ring(Model& model) {
    const int n = model.particles;
    const PhysicalConstants& c = model.constants;
    model.uniform = c.uniform();
    model.mass_kg = Eigen::VectorXd::Constant(n, model.particle_mass_kg);
    model.joint_k_bend = Eigen::VectorXd::Constant(n, model.k_bend);
    model.joint_b_bend = Eigen::VectorXd::Constant(n, model.b_bend);
    if (model.uniform) {
        model.inverse_mass = Eigen::VectorXd::Constant(n, 1.0 / model.particle_mass_kg);
        model.ring_mass_kg = model.particle_mass_kg * n;
        model.clear_height_m = 0.25 * model.circumference_m;
        return;
    }
    // Particle j holds the arc within half an edge of it, [(j - 1/2) / N, (j + 1/2) / N]: its
    // mass is that arc's, and its turning the bending of that arc. The moment along one short
    // arc is the same throughout, so its compliances add: the turning's stiffness is the arc's
    // harmonic mean of the rigidity (and a damper's likewise).
    const double cell = 1.0 / n;
    for (int j = 0; j < n; ++j) {
        const double a = (j - 0.5) * cell, b = (j + 0.5) * cell;
        double mass = 1, compliance = 1, damper_compliance = 1;  // over the arc, relative
        for (const RingSegment& s : c.segments) {
            const double share = arc_overlap(s, a, b) / cell;
            mass += share * (s.mass_factor - 1);
            compliance += share * (1 / s.rigidity_factor - 1);
            damper_compliance += share * (1 / s.damping_factor - 1);
        }
        model.mass_kg(j) = model.particle_mass_kg * mass;
        model.joint_k_bend(j) = model.k_bend / compliance;
        model.joint_b_bend(j) = model.b_bend / damper_compliance;
    }
    // A payload between particles j and j + 1 is shared by the lever rule, which keeps its
    // moment about any point of the edge.
    for (const PointPayload& p : c.payloads) {
        const double position = p.at * n - std::floor(p.at * n);
        const int j = static_cast<int>(std::floor(p.at * n)) % n;
        model.mass_kg(j) += (1 - position) * p.mass_kg;
        model.mass_kg((j + 1) % n) += position * p.mass_kg;
    }
    model.inverse_mass = model.mass_kg.cwiseInverse();
    model.ring_mass_kg = model.mass_kg.sum();
    // The bound of simulate.cpp for any masses: particle j is no higher above the lowest one, p,
    // than the arc between them, min(|j - p|, N - |j - p|) l, so the centre of gravity is at most
    // sum_j m_j arc(j, p) / M above it; the largest over p bounds every shape.
    double highest = 0;
    for (int p = 0; p < n; ++p) {
        double moment = 0;
        for (int j = 0; j < n; ++j) {
            const int steps = std::abs(j - p);
            moment += model.mass_kg(j) * std::min(steps, n - steps);
        }
        highest = std::max(highest, moment);
    }
    model.clear_height_m = highest * model.edge_length_m / model.ring_mass_kg;
}

double estimate_stable_step(const Model& model) {
    // The lightest particle and the stiffest turning bound a non-uniform ring's step.
    const double m = model.mass_kg.size() ? model.mass_kg.minCoeff() : model.particle_mass_kg;
    const double k_bend = model.joint_k_bend.size() ? model.joint_k_bend.maxCoeff() : model.k_bend;
    // Bending spring, explicit in the Verlet kicks: the stiffest mode is the zig-zag of normal
    // displacements w_j, whose turning angles are (w_{j-1} - 2 w_j + w_{j+1}) / l, so its
    // stiffness is 16 k_bend / l^2 and leapfrog needs dt < 2 / omega = l sqrt(m / k_bend) / 2.
    const double bending = 0.5 * model.edge_length_m * std::sqrt(m / k_bend);
    // Ground spring, at the start of the step, with its damper backward Euler on the rate
    // (velocity_stage.hpp): for one particle the step map is stable while
    // dt^2 k / m < 4 + 2 dt b / m, i.e. dt < (b + sqrt(b^2 + 4 k m)) / k.
    const double k = model.k_ground, b = model.b_ground;
    const double ground = (b + std::sqrt(b * b + 4.0 * k * m)) / k;
    // Self-contact has the ground's element between a particle and a segment
    // (self_contact.hpp), whose effective mass is as small as m / 2: the same bound at m / 2.
    const double self_contact = (b + std::sqrt(b * b + 2.0 * k * m)) / k;
    // The bending dampers damp the zig-zag mode too, so a damped ring stays stable well beyond
    // the bending limit; the estimate is for the undamped one.
    return std::min({bending, ground, self_contact});
}

}  // namespace ringjump
