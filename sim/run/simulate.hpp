// The run loop: a scene (model + initial shape) and run options in, an outcome out; optionally
// a recording of the time series.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/sim/step/step_policy.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>
#include <ringjump/sim/run/stop_rules.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/shapes/threads.hpp>

namespace ringjump {

// The paper's Table II is the height times a fixed weight over the stored energy (NOTES
// item 3): W = 63.8 mN, fitted to its 12 rows, not the ring's 45.1 mN.
constexpr double kPaperConversionWeight_N = 0.0638;

struct Scene {
    Model model;
    Points initial_position;  // at rest, on the ground
    // A thread-held shape's threads and knot at release (threads.hpp); the report of an outline
    // resampled into the ring (outline.hpp). Neither changes the run: they travel with the scene
    // to what reports it.
    std::optional<ThreadHold> hold = std::nullopt;
    std::optional<ResampleReport> resample = std::nullopt;
};

enum class IntegratorKind {
    implicit,  // the default: RATTLE with implicit dissipation (integrator.hpp)
    explicit_,  // the paper-style explicit baseline (explicit_integrator.hpp)
};
const char* integrator_name(IntegratorKind kind);

struct RunOptions {
    IntegratorKind integrator = IntegratorKind::implicit;
    std::optional<double> dt_s;  // time step, s; none: default_time_step(model)
    double max_time_s = 2.0;   // stop here at the latest
    // Energy appearing from nowhere beyond this fraction of the energy scale (the stored
    // energy, at least M g R / 100) is reported as an instability.
    double energy_growth_tolerance = 0.02;
    double edge_strain_tolerance = 1e-9;  // largest allowed |edge / l - 1|
    int record_every = 10;      // steps between recorded rows and frames, when recording
    // Plain mode: simulate the flight step by step up to the apex instead of taking the apex
    // from the ballistic flight (the check on the shortcut).
    bool full = false;
    // Flight look-ahead (no effect with `full` or when recording): once the ring in flight is
    // kLookAheadMargin_m clear of the ground on a parabola that rises above L/4, a copy of its
    // state is flown ahead at kLookAheadStepFactor times the step; if no particle of the copy
    // comes within kLookAheadMargin_m of the ground before its centre of gravity is too high for
    // any particle to reach the ground, the apex is taken at once from the ballistic flight.
    // Otherwise (a landing, or a low flight whose apex need not be the run's: the ring may land
    // and jump again) the run goes on step by step, as without it.
    bool look_ahead = true;
    // Self-contact forces (self_contact.hpp): non-adjacent parts of the strip closer than its
    // thickness push apart. Off, the ring may pass through itself; the outcome's clearance is
    // watched either way. The explicit baseline has none.
    bool self_contact = true;
    // The watch of the strip's clearance (min_self_clearance_m), which the forces need: off
    // (with self_contact off) only to time the feature against nothing (bench).
    bool watch_self_clearance = true;
};

enum class RunStatus { ok, unstable };

// One recorded instant.
struct SeriesRow {
    double time_s;
    double cog_height_m, cog_velocity_m_per_s;
    double normal_force_N;  // ground reaction over the last step (impulse / dt)
    double impulse_Ns;      // ground impulse accumulated since release
    int contacts;
    StateEnergy energy;
    Dissipation dissipated;
    double energy_residual;  // the ledger's imbalance so far, fraction of the energy scale
};

struct Recording {
    std::vector<SeriesRow> series;
    std::vector<double> frame_times_s;
    std::vector<Points> frames;
};

struct Outcome {
    RunStatus status = RunStatus::ok;
    std::string message;          // why it went unstable; empty when ok

    double apex_height_m = 0;     // highest centre of gravity over the run (Table I)
    double apex_time_s = 0;
    double start_height_m = 0;    // centre of gravity at release
    bool took_off = false;        // the apex was reached in flight
    double takeoff_time_s = 0;    // last loss of contact before the apex (valid if took_off)
    // Where it lands: the centre of gravity's horizontal travel from release to the apex, and,
    // at the start of the flight that reaches the apex (valid if took_off), the direction of its
    // velocity from the vertical (positive towards +x) and the ring's spin about it
    // (counterclockwise positive). Asymmetric shapes jump sideways.
    double horizontal_displacement_m = 0;
    double takeoff_angle_deg = 0;
    double takeoff_spin_rad_per_s = 0;
    double stored_energy_J = 0;   // dU, bending energy above the circle at release
    double ring_mass_kg = 0;      // M: the whole ring, with a non-uniform ring's segments and payloads
    bool uniform_ring = true;     // no segments, no payloads
    double conversion = 0;        // M g (h_apex - h_start) / dU
    double conversion_paper = 0;  // h_apex W / dU with W = 63.8 mN (NOTES item 3)
    double ground_impulse_Ns = 0;   // total normal impulse up to take-off
    double peak_ground_force_N = 0; // largest total normal force (does not converge in dt)
    // The strip's nearest approach to itself over the run: the smallest distance between
    // non-adjacent parts minus the strip's thickness (negative: they overlapped; minus the
    // thickness: they crossed), exact when below the thickness; above it the run's nearest
    // lies between half of this and this (SelfContactWatch); +infinity (null in JSON) when not
    // watched (the explicit baseline).
    // Over the steps simulated: up to where the apex is taken from the ballistic flight, the
    // look-ahead's copy included; --full watches the flight to the apex.
    double min_self_clearance_m = std::numeric_limits<double>::infinity();
    // Whether the strip met itself: a self-contact force acted, or (with them off) its parts
    // came closer than the thickness.
    bool self_contact = false;

    long steps = 0;
    long look_ahead_steps = 0;    // steps of the flight look-ahead (RunOptions::look_ahead)
    double simulated_time_s = 0;
    double wall_time_s = 0;
    double dt_s = 0;
    std::string integrator;
    int particles = 0;
    // The energy balance at the end of the run, in the ledger's terms (integrator.hpp), one
    // step behind the final state, as a fraction of dU (at least M g R / 100):
    // energy_error = (E(t) + dissipated(t) - E(0)) / dU, everything the discrete system gained
    // or lost beyond the physical dissipation; it includes the small work of the discrete edge
    // constraints (constraint_work_J), which the ledger measures. energy_residual is what is
    // left unexplained after that: energy_error - constraint_work_J / dU.
    double energy_residual = 0;
    double energy_error = 0;
    double max_energy_residual = 0;  // largest |residual| over the run, same scale
    double max_energy_gain = 0;      // largest residual over the run (energy from nowhere)
    double max_edge_strain = 0;
    double constraint_work_J = 0;  // what the discrete edge constraints did (ideal: none)
    std::string stop_reason;
    SolverCounters solver;  // of the velocity stage, summed over the steps (velocity_stage.hpp)

    StateEnergy final_energy;
    Dissipation dissipated;
};

// Checks the scene and options (InputError if unusable), then runs it. Never throws for an
// unstable run: the outcome says so. Time series are kept only when `recording` is given.
Outcome simulate(const Scene& scene, const RunOptions& options, Recording* recording = nullptr);

}  // namespace ringjump
