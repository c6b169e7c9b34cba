#include <ringjump/sim/step/step_policy.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

namespace {

// The bending constants the step rules bound a ring by: its stiffest turning on its lightest
// particle, the mean of its turnings' damping times b_bend / k_bend (the jump's energy is in
// modes of the whole ring; a short stiff segment's own modes carry little of it: the servo of
// ring-paper-servo-battery, at a quarter of the damping time, is measured in
// results/work-precision.md)
// and the most damped turning's (each the scalar for a uniform ring).
struct BendingScales {
    double k_bend = 0, mass_kg = 0;
    double mean_damping_time_s = 0, most_damping_time_s = 0;
};

BendingScales bending_scales(const Model& model) {
    if (model.uniform) {
        const double damping_time_s = model.b_bend / model.k_bend;
        return {model.k_bend, model.particle_mass_kg, damping_time_s, damping_time_s};
    }
    const Eigen::ArrayXd damping_times = model.joint_b_bend.array() / model.joint_k_bend.array();
    return {model.joint_k_bend.maxCoeff(), model.mass_kg.minCoeff(), damping_times.mean(),
            damping_times.maxCoeff()};
}

}  // namespace

double ovalling_damping_ratio(const Model& model) {
    const BendingScales bending = bending_scales(model);
    // R_flex = k_bend l and rho A = m / l, so sqrt(R_flex / (rho A)) = l sqrt(k_bend / m).
    const double l = model.edge_length_m, radius = 0.5 * model.circumference_m / kPi;
    const double omega_2 =
        6.0 / std::sqrt(5.0) * l * std::sqrt(bending.k_bend / bending.mass_kg) / (radius * radius);
    return 0.5 * omega_2 * bending.most_damping_time_s;
}

double heavy_damping_step(double ovalling_ratio) {
    // Down from the default to kDampedStepFactor of it across the ramp, linearly in zeta_2; the
    // old gain beyond, where it is the smaller.
    const double ramp = std::clamp(
        (ovalling_ratio - kDampedRampStart) / (kDampedRatio - kDampedRampStart), 0.0, 1.0);
    const double step = kDefaultTimeStep_s * (1 - (1 - kDampedStepFactor) * ramp);
    const double beyond =
        kDefaultTimeStep_s / (1 + kDampedStepGain * std::max(ovalling_ratio - kDampedRatio, 0.0));
    return std::min(step, beyond);
}

double default_time_step(const Model& model) {
    // The fastest bending mode, the zig-zag of normal displacements, has stiffness
    // 16 k_bend / l^2 per particle (model.cpp); a non-uniform ring's stiffest on its lightest
    // particle.
    const BendingScales bending = bending_scales(model);
    const double m = bending.mass_kg;
    const double omega_max = 4.0 * std::sqrt(bending.k_bend / m) / model.edge_length_m;
    // A particle on the ground's Voigt element: omega = sqrt(k / m), damping ratio
    // zeta = b / (2 sqrt(k m)). Underdamped, a particle bounces within a contact.
    const double omega_ground = std::sqrt(model.k_ground / m);
    const double ground_ratio = 0.5 * model.b_ground / std::sqrt(model.k_ground * m);
    double dt = kDefaultTimeStep_s;
    // Backward Euler's numerical damping in an underdamped bending mode is dt / tau of its
    // physical damping in every mode (tau = b_bend / k_bend); the undamped zig-zag is resolved.
    dt = std::min(dt, std::max(kBendingDampingShare * bending.mean_damping_time_s,
                               kUndampedBendingPhase / omega_max));
    dt = std::min(dt, heavy_damping_step(ovalling_damping_ratio(model)));
    dt = std::min(dt,
                  std::max(kGroundDampingShare * ground_ratio, kGroundBouncePhase) / omega_ground);
    return dt;
}

std::string default_step_refusal(const Model& model) {
    const double ratio = ovalling_damping_ratio(model);
    if (ratio <= kMaxOvallingDampingRatio) return {};
    std::ostringstream out;
    out << std::setprecision(3) << "the ring's bending damping is too heavy for the default step: its "
        << "ovalling mode is damped " << ratio << " times critical (at most " << kMaxOvallingDampingRatio
        << ": b_bend up to " << constant_value(model.constants, "b_bend") * kMaxOvallingDampingRatio / ratio
        << " N m s/rad at N = 64 on this ring); such a ring slumps rather than jumps. Give a smaller "
           "b_bend, or a step of your own (--dt)";
    return out.str();
}

}  // namespace ringjump
