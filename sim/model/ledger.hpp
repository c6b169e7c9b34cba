// Energy bookkeeping of a run: the energies a state holds, what each dissipative part took, and
// the ledger that closes the balance step by step in the integrator's own terms.
#pragma once

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>

namespace ringjump {

// Energy dissipated since the start of a run, per source (J).
struct Dissipation {
    double bending_damper_J = 0;
    double ground_damper_J = 0;
    double friction_J = 0;
    double self_contact_J = 0;  // the self-contact's Voigt elements (self_contact.hpp)
    [[nodiscard]] double total() const {
        return bending_damper_J + ground_damper_J + friction_J + self_contact_J;
    }
};

// The energies held by a state (J). Gravitational energy is M g y_cog, zero at the ground.
struct StateEnergy {
    double kinetic_J = 0;
    double bending_J = 0;
    double gravitational_J = 0;
    double ground_spring_J = 0;
    double self_contact_spring_J = 0;  // of the strip pressed into itself (self_contact.hpp)
    [[nodiscard]] double potential() const {
        return bending_J + gravitational_J + ground_spring_J + self_contact_spring_J;
    }
    [[nodiscard]] double total() const { return kinetic_J + potential(); }
};

double kinetic_energy(const Model& model, const Points& v);
// g sum m_j y_j, for any masses (a uniform ring's callers keep M g times the mean height).
double gravitational_energy(const Model& model, const Points& x);

// The energy ledger, kept in the integrator's own terms so that it closes.
//
// Kinetic energy at whole steps, 1/2 m |v_n|^2, is the wrong measure for a stiff contact: a
// particle resting on the ground is kicked down by gravity and bending and pushed back by the
// ground every step, so v_n carries a velocity it never moves with, and the ground's stage seems
// to dissipate it. The ledger uses the drift velocities u = (x_n+1 - x_n) / dt instead. With
// the conservative force F_n = F(x_n) and P_n every other impulse between the drifts,
// m (u_n+1/2 - u_n-1/2) = dt F_n + P_n, and
//   E_n = 1/2 m |u_n+1/2|^2 - dt/2 F_n . u_n+1/2 + U(x_n)
// changes by E_n - E_n-1 = W_n + [U(x_n) - U(x_n-1) + (x_n - x_n-1) . (F_n + F_n-1) / 2],
// with W_n = P_n . (u_n-1/2 + u_n+1/2) / 2 the work of the impulses: the bracket (the
// trapezoidal rule's error on the potential) vanishes for linear forces (gravity) and is
// O(dt^2) otherwise (bending). The dissipated energies are the works W_n of the bending
// dampers, the ground and friction, so E_n + dissipated - E_0 is what the balance fails to
// account for, step by step: an impact books its whole work at the step it happens. (The
// plainer 1/2 m u_n-1/2 . u_n+1/2 books half of it a step late, a transient of several percent
// of dU at a hard impact.)
struct Ledger {
    double time_s = 0;         // t_n, one step behind the state
    double energy_J = 0;       // E_n
    Dissipation dissipated;    // up to and including the impulses at t_n
    // Work of the edge constraints' impulses in the same terms. Ideal constraints do none;
    // the discrete ones do a little, which is part of the residual (a diagnostic).
    double constraint_work_J = 0;
    // Ground spring energy at t_n when the spring acts in the velocity stage: the Voigt element
    // dissipated the stage's work minus what its spring stores.
    double stage_spring_J = 0;
    // The same for the self-contact's springs, which act beside the stage.
    double self_spring_J = 0;
};

// What one step hands to the ledger: the drift velocities into and out of x_n, the
// conservative force and potential at x_n, and the impulses of the dampers and of the ground
// (friction in row 0, normal in row 1). What these do not explain of the change in drift
// velocity came from the constraints.
struct StepBooking {
    double dt, time_s;
    double potential_J;
    const Points& drift_in;
    const Points& drift_out;
    const Points& conservative_force;
    const Points& damper_impulse;
    const Points& contact_impulse;
    // The ground spring's energy at x_n when it acts in the velocity stage (0 otherwise).
    double stage_spring_J;
    // The self-contact's impulses (null when none acted) and its springs' energy at x_n.
    const Points* self_contact_impulse = nullptr;
    double self_spring_J = 0;
};

// Adds the ledger entry for t_n: E_n, and the work of each impulse at the mean drift velocity.
void book(const Model& model, const StepBooking& step, Ledger& ledger);

}  // namespace ringjump
