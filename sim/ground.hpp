// The ground y = 0: a Voigt element under each particle (eq. 3 with the rate typo mended, NOTES
// item 6) and Coulomb friction. The spring is a potential; damper and friction are implicit
// velocity stages, per particle.
#pragma once

#include <Eigen/Core>

#include "model.hpp"
#include "state.hpp"

namespace ringjump {

inline double penetration(double height_m) { return height_m < 0 ? -height_m : 0.0; }

double ground_spring_energy(const Model& model, const Points& x);
void add_ground_spring_forces(const Model& model, const Points& x, Points& force);

// What the contact stage did in one step, for the energy ledger and the recorded series.
struct ContactStep {
    double normal_impulse_Ns = 0;  // sum over particles, spring and damper, over the step
    int contacts = 0;             // particles that received a normal impulse
};

// Ground damper and friction for one step of length dt, applied to v in place.
// A particle takes part when it penetrates now or would within the step (y + dt v_y < 0).
// - Damper, backward Euler: v_y+ = v_y / (1 + dt b / m). The Voigt element never pulls, so the
//   damper may pull a leaving particle down by at most the spring's push: the total normal
//   force (spring + damper) is clamped at zero.
// - Friction, implicit Coulomb with the step's normal impulse P: the particle sticks (its
//   horizontal velocity becomes zero) if that needs at most mu_static P, otherwise it slides
//   with an impulse mu_kinetic P against its motion. Sticking is exact, so nothing creeps.
ContactStep apply_ground_damping_and_friction(const Model& model, const Points& x, double dt,
                                              Points& v);

}  // namespace ringjump
