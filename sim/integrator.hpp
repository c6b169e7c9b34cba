// One time step of the ring: the default integrator and its energy ledger.
//
// The scheme is RATTLE (velocity Verlet with exact edge constraints) for the conservative
// forces -- bending springs and gravity -- with everything stiff or dissipative in one implicit
// velocity stage between the first half kick and the drift:
//
//   1. half kick        v += dt/2m F(x_n)                 (bending springs + gravity)
//   2. velocity stage   bending dampers, the ground's Voigt elements and Coulomb friction, and
//                       the edge constraints, solved together (velocity_stage.hpp)
//   3. drift + SHAKE    x_n+1 = x_n + dt v, projected to exact edge lengths (v follows)
//   4. half kick        v += dt/2m F(x_n+1), then v projected onto the constraint tangent
//
// Why: the stiff parts of the model are dissipative or local. The ground damper alone
// (b/m = 1.4e7 1/s) would need a 1e-7 s explicit step, the bending damper about 1e-5 s; both are
// backward Euler here, the ground damper on the penetration rate over the step, so an arriving
// particle meets the ground where it arrives, not a step early. The ground spring acts at the
// start of the step (symplectic Euler: an undamped ground keeps its energy while omega dt < 2).
// Solving the stage as one system matters most at impacts: applied one after another, contact
// and constraints need several steps to settle an impact and the apex came out first order
// with a large constant (0.6 % at 1e-5 s); together it is 0.1 % at 2e-5 s. What remains explicit is the bending spring (stable below about 5e-5 s at N = 64).
// The stage changes only velocities, so the ledger books exactly what each part dissipated,
// and the energy residual measures only the Verlet error of the conservative part (second
// order). The scheme is first order overall (the stage is backward Euler).
#pragma once

#include <limits>

#include "bending.hpp"
#include "constraints.hpp"
#include "ground.hpp"
#include "model.hpp"
#include "state.hpp"
#include "velocity_stage.hpp"

namespace ringjump {

// Energy dissipated since the start of a run, per source (J).
struct Dissipation {
    double bending_damper_J = 0;
    double ground_damper_J = 0;
    double friction_J = 0;
    [[nodiscard]] double total() const { return bending_damper_J + ground_damper_J + friction_J; }
};

// The energies held by a state (J). Gravitational energy is M g y_cog, zero at the ground.
struct StateEnergy {
    double kinetic_J = 0;
    double bending_J = 0;
    double gravitational_J = 0;
    double ground_spring_J = 0;
    [[nodiscard]] double potential() const { return bending_J + gravitational_J + ground_spring_J; }
    [[nodiscard]] double total() const { return kinetic_J + potential(); }
};

StateEnergy state_energy(const Model& model, const RingState& state);
double kinetic_energy(const Model& model, const Points& v);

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
};

// Adds the ledger entry for t_n once the drift velocity out of x_n is known: E_n, and the work
// of each dissipative impulse applied at t_n at the mean drift velocity. `contact_impulse`
// holds friction in row 0 and the ground damper in row 1. What the conservative and
// dissipative impulses do not explain of the change in drift velocity came from the
// constraints; its work goes to constraint_work_J.
void update_ledger(Ledger& ledger, const Model& model, double dt, double time_s,
                   double potential_J, const Points& drift_in, const Points& drift_out,
                   const Points& conservative_force, const Points& damper_impulse,
                   const Points& contact_impulse, double stage_spring_J);

// The conservative side of a configuration: bending geometry, the force of the bending
// springs, ground springs and gravity, and their potentials. Shared by both integrators.
struct ConservativeState {
    BendingGeometry geometry;
    Points force;
    StateEnergy potential;  // kinetic_J unused
    // Whether `force` includes the ground springs: the explicit baseline's do; the default
    // integrator's act in its velocity stage instead.
    bool with_ground_spring;

    explicit ConservativeState(bool ground_springs) : with_ground_spring(ground_springs) {}

    void evaluate(const Model& model, const Points& x);
    // The energies of a state at these positions with velocities v.
    [[nodiscard]] StateEnergy energy(const Model& model, const Points& v) const;
};

// The drift and the ledger entry it completes, common to both integrators: x += dt v, SHAKE
// back onto the edge lengths (v takes the correction), then E_n and the works at t_n, with the
// drift velocities in and out of x_n. Returns false when SHAKE did not converge.
struct DriftBuffers {
    Points in;   // u_n-1/2, the drift velocity that brought the ring to x_n
    Points out;  // u_n+1/2, the drift velocity out of x_n
};
bool drift_and_book(const Model& model, double dt, double time_s, EdgeConstraints& constraints,
                    const ConservativeState& conservative, const Points& damper_impulse,
                    const Points& contact_impulse, Points& x, Points& v, DriftBuffers& drift,
                    Ledger& ledger);

struct StepReport {
    ContactStep contact;
    bool constraints_held = true;  // false: SHAKE did not converge (step far too large)
};

// Buffers of one integrating thread: the bending geometry and force at the current positions,
// the previous drift velocity, the ledger, the solvers' factorisations. One per thread; reset
// by start(); nothing is allocated by step() once a run of a given size has started.
class Integrator {
public:
    // Prepares a run from `state` with step dt (projects its velocities onto the constraints).
    void start(const Model& model, double dt, RingState& state);
    StepReport step(const Model& model, double dt, RingState& state);
    [[nodiscard]] const Ledger& ledger() const { return ledger_; }
    // No step is refused in advance: the implicit stage is stable far beyond the bending
    // spring's limit when damped, and a run that does go unstable is caught as it happens.
    static double refused_above(const Model&) { return std::numeric_limits<double>::infinity(); }
    // Energies of `state`, which must be the state last stepped (or started): the potentials
    // are those already computed for the forces.
    [[nodiscard]] StateEnergy energy(const Model& model, const RingState& state) const {
        return conservative_.energy(model, state.velocity);
    }

private:
    ConservativeState conservative_{false};  // at the current positions; ground in the stage
    DriftBuffers drift_;
    Points impulse_damper_, impulse_contact_;  // m dv of the stages at this step
    Ledger ledger_;
    VelocityStage stage_;
    EdgeConstraints constraints_;
};

}  // namespace ringjump
