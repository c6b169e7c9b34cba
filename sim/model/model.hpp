// Model constants: the ring's material and the ground as measured (PhysicalConstants), and the
// immutable per-particle constants of one discretisation derived from them (Model).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ringjump {

constexpr double kPi = 3.14159265358979323846;

// The paper's particle: its ring's circumference over 64. The paper's per-particle constants
// (k_bend, b_bend, k_ground, b_ground) are referred to it for every ring and particle count.
constexpr double kPaperDiameter_m = 0.100;
constexpr double kPaperEdge_m = kPi * kPaperDiameter_m / 64.0;

// A stretch of the ring unlike the strip, where an actuator or a battery sits: over the arc from
// `from` to `to` (fractions of the circumference from particle 0, counter-clockwise; to < from
// wraps past 0) its rigidity, bending damping and mass per unit length are the strip's times
// these factors.
struct RingSegment {
    double from = 0, to = 0;
    double rigidity_factor = 1;
    double damping_factor = 1;
    double mass_factor = 1;
};

// A point mass fixed to the ring at arc position `at` (a fraction of the circumference).
struct PointPayload {
    double at = 0;
    double mass_kg = 0;
};

// What a user sets: the paper's values by default (Section III, IV-E; NOTES items 1, 5, 6).
// Everything here is a property of the ring, its strip or the ground, independent of the particle
// count; the ring's own parts are set by a ring description (ring.hpp).
struct PhysicalConstants {
    double diameter_m = kPaperDiameter_m;   // undeformed ring diameter
    double mass_kg = 0.0046;               // whole ring (NOTES 5: 4.6 g, not 64 x 0.071 g)
    double flexural_rigidity_Nm2 = 6.95e-4;  // R_flex = E I; k_bend = R_flex / l (NOTES 1)
    // The strip's bending viscosity, like R_flex a property of its section: the damping moment
    // is this times the rate of curvature, so b_bend = this / l. The paper's b_bend = 2e-5 N m s/rad
    // on its particle: 2e-5 * kPaperEdge_m.
    double bend_damping_Nm2s = 2e-5 * (kPi * 0.100 / 64.0);
    // The ground's Voigt constants per paper particle: per unit length of strip they are these
    // over kPaperEdge_m, so a particle of length l gets these times l / kPaperEdge_m (a larger
    // ring at the same N, proportionally stiffer particles; more particles, softer ones).
    double ground_stiffness_N_per_m = 1.0e6;
    double ground_damping_Ns_per_m = 1.0e3;
    double mu_static = 0.5;
    double mu_kinetic = 0.3;
    double gravity_m_per_s2 = 9.81;
    // The strip's thickness and the strain at which it yields, which the rigidity alone does not
    // tell: the surface strain |kappa| t / 2 of a shape, and the gap at which the strip meets
    // itself (sim/shapes/shapes.hpp). Spring steel yields near 1.4 GPa with E = 206 GPa (the paper's
    // R_flex = E w t^3 / 12 with w = 12 mm, t = 0.15 mm gives E = 206 GPa): 6.8e-3.
    double strip_thickness_m = 0.15e-3;
    double yield_strain = 6.8e-3;
    // A non-uniform ring: segments (which must not overlap) and payloads over the uniform strip
    // above, whose mass_kg is then the strip's alone (ring.hpp).
    std::vector<RingSegment> segments;
    std::vector<PointPayload> payloads;

    [[nodiscard]] bool uniform() const { return segments.empty() && payloads.empty(); }

    // Empty when every constant is physical; otherwise what is wrong, naming the constant.
    [[nodiscard]] std::string validate() const;
};

// The paper's k_bend and b_bend on its particle (kPaperEdge_m), as a user might type them, for any
// ring: converting keeps the discretisation rule (k_bend = R_flex / l) in one place.
PhysicalConstants with_paper_bending(PhysicalConstants constants, double k_bend_at_64,
                                     double b_bend_at_64);

// The table of the constants a user names, one row each, as MuJoCo lists its options once: the
// command line's flags (--k-bend), constants files, the Python keywords, studies, calibration,
// the validation's messages and the README's table (`ringjump constants`) all read it here, so a
// new constant is one row (plus its law). Values are in the paper's terms: k_bend, b_bend,
// k_ground and b_ground on the paper's particle (kPaperEdge_m), as the paper gives them.
struct UserConstant {
    const char* name;         // its key in files and Python; the flag is --name with - for _
    const char* unit;         // of the value as given
    double PhysicalConstants::*field;  // where it lives
    double field_per_value;   // field = value * field_per_value
    double minimum;           // valid: value > minimum (open) or >= minimum
    bool minimum_open;
    const char* description;
    [[nodiscard]] double value(const PhysicalConstants& c) const { return c.*field / field_per_value; }
    void set(PhysicalConstants& c, double v) const { c.*field = v * field_per_value; }
    [[nodiscard]] double default_value() const { return value(PhysicalConstants{}); }
    [[nodiscard]] std::string flag() const;      // --k-bend
    [[nodiscard]] std::string rule() const;      // "positive", "non-negative"
    [[nodiscard]] bool valid(double v) const;    // finite and within the range
};
const std::vector<UserConstant>& user_constants();
// The row of `name`; InputError listing the names for any other.
const UserConstant& user_constant(const std::string& name);

// The names of the table's rows, in order: k_bend, b_bend, k_ground, b_ground, mu_static, mu_kinetic.
const std::vector<std::string>& constant_names();
bool is_constant_name(const std::string& name);
// Reads or sets one by name; InputError for any other name.
double constant_value(const PhysicalConstants& constants, const std::string& name);
void set_constant(PhysicalConstants& constants, const std::string& name, double value);

// Constants of one discretisation into N particles. Immutable during a run. A non-uniform ring
// has its own mass at each particle and its own bending constants at each turning (particle j's
// turning stands for the arc within l / 2 of it); a uniform ring has every one equal to the
// scalars, and the scalar code paths, so the same bits as before there were profiles.
struct Model {
    PhysicalConstants constants;
    int particles = 64;
    double circumference_m = 0;  // L = pi d
    double edge_length_m = 0;    // l = L / N, fixed by the constraints
    double particle_mass_kg = 0;  // M / N
    double k_bend = 0;           // N m / rad, = R_flex / l
    double b_bend = 0;           // N m s / rad, = (b_bend l) / l
    double k_ground = 0;         // N / m per particle, = k_ground l / kPaperEdge_m
    double b_ground = 0;         // N s / m per particle, = b_ground l / kPaperEdge_m
    double rest_turning_rad = 0;  // 2 pi / N: the circle is the rest shape

    bool uniform = true;
    Eigen::VectorXd mass_kg;       // each particle's (N)
    Eigen::VectorXd inverse_mass;  // 1 / mass_kg, 1/kg
    Eigen::VectorXd joint_k_bend;  // N m / rad, at each particle's turning
    Eigen::VectorXd joint_b_bend;  // N m s / rad
    double ring_mass_kg = 0;       // the whole ring with its segments and payloads
    // The height above its lowest point that no ring of this mass distribution can hold its
    // centre of gravity above (L/4 for a uniform ring; simulate.cpp): in flight above it, no
    // particle can reach the ground.
    double clear_height_m = 0;

    [[nodiscard]] double total_mass() const { return ring_mass_kg; }
    // The particles' masses where they differ (for centres and spins, geometry.hpp), else null.
    [[nodiscard]] const Eigen::VectorXd* unequal_masses() const { return uniform ? nullptr : &mass_kg; }
    [[nodiscard]] double weight_N() const { return total_mass() * constants.gravity_m_per_s2; }
};

// Throws InputError when the constants are not physical or N is too small.
Model make_model(const PhysicalConstants& constants, int particles);
// Sets the model's masses, turnings' constants, ring mass and clear height from its constants'
// segments and payloads (make_model calls it; a test that edits a model's scalars may again).
void describe_along_the_ring(Model& model);

// A segment's share of the circumference, and how much of the arc [a, b] (fractions of the
// circumference, any turn) it covers.
double arc_length(const RingSegment& segment);
double arc_overlap(const RingSegment& segment, double a, double b);

// Largest step at which the explicit parts of the default integrator stay stable: the bending
// spring without damping (the ring's stiffest mode), the ground spring with its damper, and the
// same element in self-contact (model.cpp).
double estimate_stable_step(const Model& model);

}  // namespace ringjump
