// The plain explicit baseline, in the paper's style: every force evaluated at the start of the
// step (bending springs and dampers, the Voigt ground, gravity), symplectic Euler, the same
// exact edge constraints as the default, and Coulomb friction decided particle by particle each
// step (stick if that takes at most mu_static times the normal impulse). It needs a step below
// 2 m / b_ground (1.4e-7 s at the paper's constants) to be stable, and refuses a larger one; it
// is the reference against which the default's speed is measured, and a check of it.
#pragma once

#include <optional>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/step/integrator.hpp>

namespace ringjump {

// Largest stable step of the explicit scheme: the ground damper (2 m / b), the ground spring
// (2 sqrt(m / k)), the bending damper (m l^2 / (8 b)) and the bending spring.
double estimate_explicit_stable_step(const Model& model);

class ExplicitIntegrator {
public:
    void start(const Model& model, double dt, RingState& state);
    void prepare(const Model& model, const RingState& state);
    StepReport step(const Model& model, double dt, RingState& state);
    // Above its stable step the clamped ground damper can return a finite, wrong height with
    // no energy gain to show for it, and that step is known exactly: such a step is refused.
    static double refused_above(const Model& model) { return estimate_explicit_stable_step(model); }
    // No self-contact in the baseline: the switch is ignored and no distance is checked.
    void set_self_contact(bool, bool = true) {}
    [[nodiscard]] std::optional<double> checked_self_distance() const { return std::nullopt; }
    [[nodiscard]] StateEnergy energy(const Model& model, const RingState& state) const {
        return conservative_.energy(model, state.velocity);
    }

private:
    ConservativeState conservative_{true};  // at the current positions, ground springs included
    Points impulse_damper_, impulse_contact_;
    Eigen::VectorXd rates_;
    EdgeConstraints constraints_;
};

}  // namespace ringjump
