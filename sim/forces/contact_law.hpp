// The ground's law at one particle, as the implicit velocity stage uses it: how a particle's
// contact mode (free, held, sliding) becomes an effective mass and a target velocity for the
// coupled solve, and how the solve's answer is judged against the mode: the Voigt element never
// pulls, static friction holds up to mu_static times the normal impulse, sliding friction is
// mu_kinetic times it against the sliding. One particle at a time, no linear algebra.
#pragma once

#include <Eigen/Core>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump {

// The law's constants over one step.
struct GroundLaw {
    double mass = 0;          // of a particle, kg
    double dt = 0;            // s
    double k = 0, b = 0;      // the Voigt element under a particle, N/m and N s/m
    double mu_static = 0, mu_kinetic = 0;
    // Impulses smaller than this are rounding: 1e-12 of the particle's weight over the step.
    double impulse_floor = 0;
    // The damper as an added mass in y: its impulse b (d1 - d0), with d1 = -(y + dt v+_y) the
    // penetration after the drift, is linear in v+_y with slope dt b.
    [[nodiscard]] double contact_mass() const { return dt * b; }
    // Decisions need a margin beyond rounding, or mirror-image particles of a symmetric ring
    // decide differently: 1e-10 m/s, as an impulse.
    [[nodiscard]] double margin() const { return mass * kVelocityMargin; }

    static constexpr double kVelocityMargin = 1e-10;
    // Held: the ground grips a sticking particle as a tangential mass kGripMass times its own,
    // so it creeps at 1e-4 of the velocity it would have. Not infinite: a row of held particles
    // with free ones between, all on a flat ground, would leave the edge constraints along it
    // redundant. Not larger: the solve's rounding grows with the ratio of masses, and at 1e6 it
    // broke a symmetric ring's symmetry (1e-6 m at its first landing; at 1e4 it stays symmetric
    // to 1e-12 m).
    static constexpr double kGripMass = 1e4;
    // Switching one round at a time can cycle: a particle at the rim of a contact patch, exactly
    // at zero force, presses when free and pulls when held, and friction adds genuine choices.
    // So a particle may switch on/off, and stick/slide, at most this many times a step; then it
    // keeps its mode until the next step (counted: SolverCounters).
    static constexpr int kMaxSwitches = 3;
};

GroundLaw ground_law(const Model& model, double dt);

// One particle's contact over one step: its mode and slide impulse (what friction remembers,
// kept in the state between steps) and what the step has done with it so far.
struct ParticleContact {
    ContactMode mode = ContactMode::free;
    double slide_impulse = 0;    // N s, the friction impulse while sliding
    double resting_impulse = 0;  // (dt k - b) d0: the element's impulse with d1 = 0
    int on_off_switches = 0, friction_switches = 0;
    bool slid = false;           // it slid at some round of this step
    [[nodiscard]] bool capped() const {
        return on_off_switches >= GroundLaw::kMaxSwitches ||
               friction_switches >= GroundLaw::kMaxSwitches;
    }
};

// The step's start for a particle at height y with velocity v- (after the half kick): its
// mode carried over, a free particle that would enter the ground within the step starts held
// (a contact usually stays as it was: Coulomb friction has a memory).
ParticleContact begin_step(const GroundLaw& law, ContactMode mode, double slide_impulse,
                           double height_m, double vy_minus);

// What the solve sees of a particle: its effective inverse masses per axis and the velocity it
// would have with the ground's own impulses alone (v^).
struct ContactResponse {
    Eigen::Vector2d inverse_mass;
    Eigen::Vector2d target_velocity;
};
ContactResponse respond(const GroundLaw& law, const ParticleContact& contact, double height_m,
                        const Eigen::Vector2d& v_minus);

// The ground's impulse on the particle once the solve has given v+, with `chain` the impulse
// of the dampers and edges on it: friction in x, normal in y.
inline Eigen::Vector2d ground_impulse(const GroundLaw& law, const Eigen::Vector2d& v_minus,
                                      const Eigen::Vector2d& v_plus, const Eigen::Vector2d& chain) {
    return law.mass * (v_plus - v_minus) - chain;
}

// Checks the mode against the solve's answer and switches it when they contradict (within the
// switch caps): a free particle that would press is taken into contact; a held one that needs
// more than mu_static times its normal impulse slides with mu_kinetic times it in the needed
// direction; a contact that would pull lets go; a sliding one sticks once friction would
// reverse it, else its slide impulse follows the normal impulse.
enum class Judgement { holds, switched, slide_impulse_moved };
Judgement judge(const GroundLaw& law, ParticleContact& contact, double height_m,
                const Eigen::Vector2d& v_minus, const Eigen::Vector2d& v_plus,
                const Eigen::Vector2d& chain);

}  // namespace ringjump
