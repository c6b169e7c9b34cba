// The one default-step policy: the time step every command and the Python module take for a
// model when none is given (each rule continuous in the constants, so that a fit or a study
// that moves a constant moves the step smoothly).
#pragma once

#include <string>

#include <ringjump/sim/model/model.hpp>

namespace ringjump {

// The default integrator's step at the paper's constants, where no rule below binds; its error
// on the paper's 12 scenes is measured in results/work-precision.md.
constexpr double kDefaultTimeStep_s = 1.5e-5;

// The rules, each a limit on the step (their constants were set from dense sweeps of b_bend and
// b_ground on the 12 scenes against references at an eighth of the step; the damping table of
// results/work-precision.md measures each):
// - Lightly damped bending: backward Euler adds to a bending mode of frequency omega a
//   numerical damping ratio of about omega dt / 2, against the physical omega tau / 2
//   (tau = b_bend / k_bend, the damper having the spring's form): the share dt / tau is the same
//   in every mode, and is kept below kBendingDampingShare; a non-uniform ring's mean tau over
//   its turnings. A nearly undamped ring is resolved instead, its zig-zag (the fastest mode,
//   omega_max) at omega_max dt = kUndampedBendingPhase: the undamped ring's contacts excite it.
// - The ground: a particle on its Voigt element (omega, zeta) at omega dt <=
//   kGroundDampingShare zeta (numerical damping a fraction of the physical), or, nearly
//   undamped, its bounce resolved at omega dt = kGroundBouncePhase.
// - Heavily damped bending (damping ratio zeta_2 of the ring's slowest bending mode, the
//   ovalling of a free ring, above kDampedRampStart): the first-order error of the push-off
//   grows there, so the step falls linearly in zeta_2 from the default to kDampedStepFactor of
//   it at kDampedRatio, and beyond as 1 / (1 + kDampedStepGain (zeta_2 - kDampedRatio)) where
//   that is the smaller.
inline constexpr double kGroundDampingShare = 0.6;
inline constexpr double kGroundBouncePhase = 0.025;
inline constexpr double kUndampedBendingPhase = 0.04;
inline constexpr double kBendingDampingShare = 0.125;
inline constexpr double kDampedRampStart = 0.08;
inline constexpr double kDampedRatio = 0.1;
inline constexpr double kDampedStepFactor = 0.2;
inline constexpr double kDampedStepGain = 3.0;

// The damping ratio of the ring's ovalling mode (n = 2 of a free ring: omega_2 = 6 / sqrt(5)
// sqrt(R_flex / (rho A)) / R^2; the damper has the spring's form, so zeta_2 = omega_2 b / (2 k)).
// A non-uniform ring: the stiffest turning on the lightest particle, the most damped ratio.
double ovalling_damping_ratio(const Model& model);
// The heavy-damping limit alone, for a ring whose ovalling mode has damping ratio zeta_2.
double heavy_damping_step(double ovalling_ratio);
// The default integrator's step for `model`: kDefaultTimeStep_s, or less where a rule binds.
double default_time_step(const Model& model);

// The most damped ring the default step takes: its ovalling mode at kMaxOvallingDampingRatio
// times critical damping. Beyond, the ring slumps rather than jumps, and the heavy-damping rule
// would take a step so short that a run lasts minutes; such a ring is refused at once (a run
// given its own step still runs). Why, or empty when the model is within the limit.
inline constexpr double kMaxOvallingDampingRatio = 2.0;
std::string default_step_refusal(const Model& model);

}  // namespace ringjump
