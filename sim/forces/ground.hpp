// The ground y = 0: a Voigt element under each particle (eq. 3 with the rate typo mended, NOTES
// item 6) and Coulomb friction. Here: the spring's energy and its force as a potential (the
// explicit baseline's); the default integrator applies the whole element and the friction in
// its implicit velocity stage (velocity_stage.hpp).
#pragma once

#include <Eigen/Core>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump {

inline double penetration(double height_m) { return height_m < 0 ? -height_m : 0.0; }

double ground_spring_energy(const Model& model, const Points& x);
void add_ground_spring_forces(const Model& model, const Points& x, Points& force);

// What the contact stage did in one step, for the energy ledger and the recorded series.
struct ContactStep {
    double normal_impulse_Ns = 0;  // sum over particles, spring and damper, over the step
    int contacts = 0;             // particles that received a normal impulse
};

}  // namespace ringjump
