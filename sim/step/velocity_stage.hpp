// The default integrator's implicit velocity stage: bending dampers, ground contacts (Voigt
// element and Coulomb friction, contact_law.hpp) and the edge-length constraints, solved
// together in one step.
//
// Why together: a particle striking the ground is stopped by the contact while its neighbours,
// tied to it by rigid edges, keep moving. Applied one after another, once a step, the contact
// and the constraints settle the impact over several steps instead of one, and the energy the
// impact dissipates comes out first order in dt with a large constant. Solved together, the
// impact is the coupled inelastic impact of the chain, whatever the step.
//
// The stage, at positions x_n with the velocities v- after the first half kick, finds v+ with
//   M (v+ - v-) = G^T lambda_g + J^T lambda_d + contact impulses
//   G v+ = 0                              edge lengths do not change (rows of G: edge rates)
//   lambda_d = -dt b_bend J v+            bending dampers, backward Euler (rows of J: turning rates)
//   P_n = dt k d0 + b (d1 - d0)           ground: the spring at the penetration d0 now, the
//                                         damper on the rate to d1 = -(y + dt v+_y) after the
//                                         drift (backward Euler); the element never pulls
//   friction: stick (held, v+_x ~ 0) if that needs at most mu_static P_n, else mu_kinetic P_n
//   against the sliding; a sliding particle sticks once friction would reverse it.
// A contact in y acts as an added mass with a target velocity, a sticking particle as a
// tangential mass 1e4 times its own (contact_law.hpp), so the multipliers of G and J alone
// remain: (K W K^T + D) lambda = -K v^ with K = [G; J], W the effective inverse masses, D the
// dampers' compliance 1 / (dt b_bend). Interleaving edge and turning rows makes it a cyclic
// band matrix of half-bandwidth 4 (CyclicBandSolver). Which particles touch and which stick is
// found by rounds of solve and judge: one round in flight, a few in contact.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/forces/contact_law.hpp>
#include <ringjump/sim/model/cyclic_band.hpp>
#include <ringjump/sim/forces/ground.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump {

// What the stage's solver did in one step, so that a silent cap cannot hide (summed over a run
// in the outcome).
struct SolverCounters {
    long rounds = 0;          // solve-and-judge rounds
    long factorisations = 0;  // of the band matrix (one per change of the contact set)
    long capped = 0;          // particles that reached a switch cap and kept their mode
    long left_pulling = 0;    // contacts that ended the step pulling (held there by a cap)
    long round_limit = 0;     // steps that ended at the round limit with switches pending
    void add(const SolverCounters& other);
};

// The stage's result for the step: the ground's impulses, the counters.
struct StageReport {
    ContactStep contact;
    SolverCounters solver;
};

// Buffers of the stage for one integrating thread (nothing here outlives a step's meaning).
class VelocityStage {
public:
    // Rows of the stage touching one particle, and their gradients in its velocity.
    static constexpr int kRowsPerParticle = 5;
    struct ParticleRows {
        int row[kRowsPerParticle];                   // its consecutive rows, cyclically
        Eigen::Vector2d gradient[kRowsPerParticle];  // d(row)/d(v_p)
    };

    // Applies the stage at the state's positions (with their bending geometry) to the state's
    // velocity, v- in, v+ out, updating its contact modes and slide impulses. Writes the
    // impulses m (v+ - v-) of the dampers (damper_impulse) and of the ground (contact_impulse:
    // friction in row 0, normal in row 1); what the constraints did is the rest.
    StageReport apply(const Model& model, const GroundLaw& law, const BendingGeometry& geometry,
                      RingState& state, Points& damper_impulse, Points& contact_impulse);

    // How the last apply()'s v+ would change for an added impulse on v- (2 x N, N s), with its
    // contact modes as they ended: the stage is linear in v- for fixed modes (the
    // self-contact's compliance, integrator.cpp).
    void response(const Points& impulse, Points& dv);

private:
    void set_rows(const Model& model, const Points& x, const BendingGeometry& geometry);
    // The matrix for the current effective masses, factorised.
    void assemble(const Model& model, double dt);
    // One solve for v+ from v^.
    void solve(Points& v);

    std::vector<GroundLaw> laws_;  // each particle's, when their masses differ
    std::vector<ParticleContact> contact_;
    Eigen::Matrix2Xd inverse_mass_;  // effective, per particle and axis
    Points v_minus_;                 // v- on entry
    Points v_hat_;                   // velocity with the ground's own impulses, no constraints
    Points chain_;                   // impulse of the dampers and edges on each particle
    Points damper_part_;             // the dampers' share of it
    Eigen::VectorXd multipliers_;
    std::vector<ParticleRows> rows_;  // at this step's positions
    CyclicBandSolver solver_;
};

}  // namespace ringjump
