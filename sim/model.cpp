#include "model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "errors.hpp"
#include "limits.hpp"

namespace ringjump {

namespace {

// Appends "name = value must be ..." to `out` when `ok` is false or the value is not finite.
void check(std::ostringstream& out, bool ok, const char* name, double value, const char* rule) {
    if (!ok || !std::isfinite(value)) {
        if (out.tellp() > 0) out << "; ";
        out << name << " = " << value << " must be " << rule;
    }
}

}  // namespace

std::string PhysicalConstants::validate() const {
    std::ostringstream out;
    check(out, diameter_m > 0, "diameter_m", diameter_m, "positive");
    check(out, mass_kg > 0, "mass_kg", mass_kg, "positive");
    check(out, flexural_rigidity_Nm2 > 0, "flexural_rigidity_Nm2", flexural_rigidity_Nm2,
          "positive");
    check(out, bend_damping_Nm2s >= 0, "bend_damping_Nm2s", bend_damping_Nm2s, "non-negative");
    check(out, ground_stiffness_N_per_m > 0, "k_ground", ground_stiffness_N_per_m, "positive");
    check(out, ground_damping_Ns_per_m >= 0, "b_ground", ground_damping_Ns_per_m, "non-negative");
    check(out, mu_static >= 0, "mu_static", mu_static, "non-negative");
    check(out, mu_kinetic >= 0, "mu_kinetic", mu_kinetic, "non-negative");
    check(out, mu_kinetic <= mu_static, "mu_kinetic", mu_kinetic,
          "at most mu_static (kinetic friction cannot exceed static)");
    check(out, gravity_m_per_s2 > 0, "gravity_m_per_s2", gravity_m_per_s2, "positive");
    check(out, strip_thickness_m > 0 && strip_thickness_m < 0.1 * diameter_m, "thickness_m",
          strip_thickness_m, "positive and under a tenth of the diameter");
    check(out, yield_strain > 0, "yield_strain", yield_strain, "positive");
    return out.str();
}

PhysicalConstants with_paper_bending(PhysicalConstants constants, double k_bend_at_64,
                                     double b_bend_at_64) {
    constants.flexural_rigidity_Nm2 = k_bend_at_64 * kPaperEdge_m;
    constants.bend_damping_Nm2s = b_bend_at_64 * kPaperEdge_m;
    return constants;
}

const std::vector<std::string>& constant_names() {
    static const std::vector<std::string> names = {"k_bend",   "b_bend",    "k_ground",
                                                   "b_ground", "mu_static", "mu_kinetic"};
    return names;
}

bool is_constant_name(const std::string& name) {
    for (const std::string& n : constant_names())
        if (n == name) return true;
    return false;
}

double constant_value(const PhysicalConstants& c, const std::string& name) {
    if (name == "k_bend") return c.flexural_rigidity_Nm2 / kPaperEdge_m;
    if (name == "b_bend") return c.bend_damping_Nm2s / kPaperEdge_m;
    if (name == "k_ground") return c.ground_stiffness_N_per_m;
    if (name == "b_ground") return c.ground_damping_Ns_per_m;
    if (name == "mu_static") return c.mu_static;
    if (name == "mu_kinetic") return c.mu_kinetic;
    throw InputError("unknown constant '" + name +
                     "' (k_bend, b_bend, k_ground, b_ground, mu_static, mu_kinetic)");
}

void set_constant(PhysicalConstants& c, const std::string& name, double value) {
    if (name == "k_bend") c = with_paper_bending(c, value, constant_value(c, "b_bend"));
    else if (name == "b_bend") c = with_paper_bending(c, constant_value(c, "k_bend"), value);
    else if (name == "k_ground") c.ground_stiffness_N_per_m = value;
    else if (name == "b_ground") c.ground_damping_Ns_per_m = value;
    else if (name == "mu_static") c.mu_static = value;
    else if (name == "mu_kinetic") c.mu_kinetic = value;
    else (void)constant_value(c, name);  // the error for an unknown name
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
    return model;
}

double estimate_stable_step(const Model& model) {
    const double m = model.particle_mass_kg;
    // Bending spring, explicit in the Verlet kicks: the stiffest mode is the zig-zag of normal
    // displacements w_j, whose turning angles are (w_{j-1} - 2 w_j + w_{j+1}) / l, so its
    // stiffness is 16 k_bend / l^2 and leapfrog needs dt < 2 / omega = l sqrt(m / k_bend) / 2.
    const double bending = 0.5 * model.edge_length_m * std::sqrt(m / model.k_bend);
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
