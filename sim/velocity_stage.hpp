// The default integrator's implicit velocity stage: bending dampers, ground contacts (Voigt
// element and Coulomb friction) and the edge-length constraints, solved together in one step.
//
// Why together: a particle striking the ground is stopped by the contact while its neighbours,
// tied to it by rigid edges, keep moving. Applied one after another, once a step, the contact
// and the constraints settle the impact over several steps instead of one, and the energy the
// impact dissipates comes out first order in dt with a large constant (1.6 mJ of the dish's
// 116 mJ too much at dt = 1e-5 s). Solved together, the impact is the coupled inelastic impact
// of the chain, whatever the step.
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
// tangential mass 1e4 times its own, so the multipliers of G and J alone remain: (K W K^T + D) lambda =
// -K v^ with K = [G; J], W the effective inverse masses, D the dampers' compliance
// 1 / (dt b_bend). Interleaving edge and turning rows makes it a
// cyclic band matrix of half-bandwidth 4 (CyclicBandSolver). Which particles touch and which
// stick is found by an active-set loop: one solve in flight, a few in contact (apply()).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bending.hpp"
#include "cyclic_band.hpp"
#include "ground.hpp"
#include "model.hpp"
#include "state.hpp"

namespace ringjump {

class VelocityStage {
public:
    // Rows of the stage touching one particle, and their gradients in its velocity
    // (velocity_stage.cpp).
    static constexpr int kRowsPerParticle = 5;
    struct ParticleRows {
        int first;                                   // the first of its consecutive rows
        Eigen::Vector2d gradient[kRowsPerParticle];  // d(row)/d(v_p)
    };

    // Applies the stage to v at positions x (with their bending geometry). Writes the impulses
    // m (v+ - v-) of the dampers (damper_impulse) and of the ground (contact_impulse: friction
    // in row 0, normal in row 1); what the constraints did is the rest.
    ContactStep apply(const Model& model, const Points& x, const BendingGeometry& geometry,
                      double dt, Points& v, Points& damper_impulse, Points& contact_impulse);
    // Forgets the last step's contacts (the start of a run).
    void reset();

private:
    enum class Contact : unsigned char { none, stick, slide };
    struct RoundChange {
        bool contact_set = false;    // a particle switched on/off or stick/slide
        bool slide_impulse = false;  // a sliding particle's friction impulse moved
    };
    // The step's contact set from the last step's and the particles arriving; v- and the
    // ground's resting impulses.
    void start_step(const Model& model, const Points& x, double dt, const Points& v);
    // Effective inverse masses and v^ (the velocity with the ground's own impulses) for the
    // current contact set.
    void set_effective_masses(const Model& model, const Points& x, double dt);
    // The matrix for the current effective masses, factorised; then one solve for v+.
    void assemble(const Model& model, double dt);
    void solve(const Points& v_hat, Points& v);
    // Checks each particle against the solve's v+ and switches those that contradict it.
    RoundChange judge_contacts(const Model& model, const Points& x, double dt, const Points& v);

    std::vector<Contact> contact_;
    std::vector<int> on_off_switches_;    // in this step
    std::vector<int> friction_switches_;  // stick/slide, in this step
    std::vector<bool> slid_;              // slid at some round of this step
    Eigen::VectorXd resting_impulse_; // dt k d0 - b d0 of each particle
    Eigen::VectorXd slide_impulse_;   // sliding: the friction impulse
    Eigen::Matrix2Xd inverse_mass_;   // effective, per particle and axis
    Points v_minus_;                  // v- on entry
    Points v_hat_;                    // velocity with the ground's own impulses, no constraints
    Points chain_;                    // impulse of the dampers and edges on each particle
    Points damper_part_;              // the dampers' share of it
    Eigen::VectorXd multipliers_;
    std::vector<ParticleRows> rows_;  // at this step's positions
    std::vector<double> band_;        // the matrix, row by row, before it goes to the solver
    CyclicBandSolver solver_;
};

}  // namespace ringjump
