// One time step of the ring by the default integrator, as named stages over a complete state.
//
// The scheme is RATTLE (velocity Verlet with exact edge constraints) for the conservative
// forces -- bending springs and gravity -- with everything stiff or dissipative in one implicit
// velocity stage between the first half kick and the drift:
//
//   1. half kick        v += dt/2m F(x_n)                 (bending springs + gravity)
//   2. velocity stage   bending dampers, the ground's Voigt elements and Coulomb friction, and
//                       the edge constraints, solved together (velocity_stage.hpp)
//   1b. self-contact   non-adjacent parts closer than the strip's thickness pushed apart, each
//                       pair implicitly, just before the stage (self_contact.hpp)
//   3. drift + SHAKE    x_n+1 = x_n + dt v, projected to exact edge lengths (v follows)
//   4. book             the ledger's entry for t_n (ledger.hpp)
//   5. forces           F(x_n+1), the constraints factorised at x_n+1
//   6. half kick        v += dt/2m F(x_n+1), then v projected onto the constraint tangent
//
// Why: the stiff parts of the model are dissipative or local. The ground damper alone
// (b/m = 1.4e7 1/s) would need a 1e-7 s explicit step, the bending damper about 1e-5 s; both are
// backward Euler here, the ground damper on the penetration rate over the step, so an arriving
// particle meets the ground where it arrives, not a step early. The ground spring acts at the
// start of the step (symplectic Euler: an undamped ground keeps its energy while omega dt < 2).
// Solving the stage as one system matters most at impacts: applied one after another, contact
// and constraints need several steps to settle an impact; together they settle it in one. What
// remains explicit is the bending spring (stable below about 5e-5 s at N = 64 undamped).
// The stage changes only velocities, so the ledger books exactly what each part dissipated,
// and the energy residual measures only the Verlet error of the conservative part (second
// order). The scheme is first order overall (the stage is backward Euler).
//
// Everything a step changes is in the RingState (state.hpp): positions, velocities, the drift
// velocity, the friction memory, SHAKE's guess, the ledger. The integrator object holds only
// what a step derives from the state (forces, factorisations) and scratch buffers, so a state
// copied from another run is stepped after prepare().
#pragma once

#include <limits>
#include <optional>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/forces/contact_law.hpp>
#include <ringjump/sim/forces/ground.hpp>
#include <ringjump/sim/model/ledger.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/forces/self_contact.hpp>
#include <ringjump/sim/model/state.hpp>
#include <ringjump/sim/step/velocity_stage.hpp>

namespace ringjump {

StateEnergy state_energy(const Model& model, const RingState& state);

// The constants of a step of size dt.
struct StepContext {
    double dt = 0;
    double half_kick = 0;  // dt / 2m: velocity per unit force over half a step
    const Eigen::VectorXd* inverse_masses = nullptr;  // a non-uniform ring's: then dt / 2m_j each
    GroundLaw ground;      // the contact law's constants over the step
};
StepContext step_context(const Model& model, double dt);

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

// Stages shared by both integrators.
// v += dt/2m F.
void kick(const StepContext& step, const Points& force, Points& v);
// x += dt v, SHAKE back onto the edge lengths (v takes the correction, so that it is the drift
// velocity (x_n+1 - x_n) / dt without the rounding of that difference). False when SHAKE did
// not converge.
bool drift(const Model& model, const StepContext& step, EdgeConstraints& constraints,
           RingState& state);
// The ledger's entry for t_n once the drift velocity out of x_n is in state.velocity; then that
// velocity becomes the state's drift velocity. The self-contact's impulses (null when none
// acted) and its springs' energy at x_n, when it acts.
void book_step(const Model& model, const StepContext& step, const ConservativeState& conservative,
               const Points& damper_impulse, const Points& contact_impulse, RingState& state,
               const Points* self_contact_impulse = nullptr, double self_spring_J = 0);
// Sets the state's integrator memory for a run from here: no contacts, no guess, the ledger
// at zero, and leapfrog's drift velocity half a step before (v - dt/2m F).
void reset_memory(const StepContext& step, const ConservativeState& conservative, RingState& state);

struct StepReport {
    ContactStep contact;
    SolverCounters solver;
    bool constraints_held = true;  // false: SHAKE did not converge (step far too large)
    SelfContactStep self_contact;
    // The ring's distance to itself at the new positions when the watch checked it (else it
    // is at least twice the thickness); never set by the explicit baseline, which has no
    // self-contact.
    std::optional<double> self_distance_m;
};

// The default integrator: the workspace of one integrating thread (one per thread; nothing is
// allocated by step() once a run of a given size has started).
class Integrator {
public:
    // Prepares a run from `state` with step dt: projects its velocities onto the constraints
    // and sets its integrator memory.
    void start(const Model& model, double dt, RingState& state);
    // Derives what a step needs from a state that was stepped elsewhere (a copy, a saved run).
    void prepare(const Model& model, const RingState& state);
    StepReport step(const Model& model, double dt, RingState& state);
    // Self-contact forces on (the default) or off; the watch reports distances either way
    // unless it is off too (forces need it).
    void set_self_contact(bool forces, bool watch = true) {
        self_contact_on_ = forces && watch;
        watch_on_ = watch;
        if (!watch) self_watch_ = SelfContactWatch{};
    }
    // The distance checked at the state last prepared (start(): the initial one), if checked.
    [[nodiscard]] std::optional<double> checked_self_distance() const {
        return self_watch_.checked_distance();
    }
    // No step is refused in advance: the implicit stage is stable far beyond the bending
    // spring's limit when damped, and a run that does go unstable is caught as it happens.
    static double refused_above(const Model&) { return std::numeric_limits<double>::infinity(); }
    // Energies of `state`, which must be the state last stepped or prepared: the potentials are
    // those already computed for the forces.
    [[nodiscard]] StateEnergy energy(const Model& model, const RingState& state) const {
        StateEnergy energy = conservative_.energy(model, state.velocity);
        energy.self_contact_spring_J = self_spring_J_;
        return energy;
    }
    // The last step's ground impulses on each particle: friction in row 0, normal in row 1.
    [[nodiscard]] const Points& contact_impulse() const { return impulse_contact_; }

private:
    ConservativeState conservative_{false};  // at the state's positions; ground in the stage
    EdgeConstraints constraints_;            // factorised at the state's positions
    VelocityStage stage_;
    Points impulse_damper_, impulse_contact_;  // m dv of the stages at this step
    bool self_contact_on_ = true, watch_on_ = true;
    SelfContactWatch self_watch_;  // at the state's positions
    double self_spring_J_ = 0;     // the self-contact springs' energy there (0 when off)
    double last_dt_ = 0;           // the step last taken or started with: the watch's reach
    Points impulse_self_;          // m dv of the self-contact at this step
};

}  // namespace ringjump
