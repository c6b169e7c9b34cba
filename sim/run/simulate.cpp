#include <ringjump/sim/run/simulate.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/step/explicit_integrator.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

namespace {

void validate(const Scene& scene, const RunOptions& options) {
    const Model& model = scene.model;
    auto readable = [](double v) {
        std::ostringstream out;
        out << v;
        return out.str();
    };
    if (options.dt_s && (!(*options.dt_s > 0) || !std::isfinite(*options.dt_s)))
        throw InputError("dt = " + readable(*options.dt_s) + " s must be positive");
    if (!(options.max_time_s > 0) || !std::isfinite(options.max_time_s))
        throw InputError("max_time = " + readable(options.max_time_s) + " s must be positive");
    if (options.dt_s && options.max_time_s / *options.dt_s > kMaxSteps)
        throw InputError("max_time / dt = " + readable(options.max_time_s) + " s / " +
                         readable(*options.dt_s) + " s is " +
                         readable(options.max_time_s / *options.dt_s) + " steps, above the limit of " +
                         readable(kMaxSteps) + " steps; give a larger dt or a shorter max_time");
    if (options.record_every < 1) throw InputError("record_every must be at least 1");
    if (options.self_contact && !options.watch_self_clearance)
        throw InputError("self-contact forces need the watch of the strip's clearance");
    const Points& x = scene.initial_position;
    if (x.cols() != model.particles)
        throw InputError("the initial shape has " + std::to_string(x.cols()) +
                         " particles, the model " + std::to_string(model.particles));
    if (!x.allFinite()) throw InputError("the initial shape has non-finite coordinates");
    if (const double strain = max_edge_strain(model, x); strain > 1e-9) {
        std::ostringstream out;
        out << "the initial shape's edges differ from l = " << model.edge_length_m * 1e3
            << " mm by up to " << strain << " (relative); build it with the shape functions";
        throw InputError(out.str());
    }
    if (x.row(1).minCoeff() < -1e-9)
        throw InputError("the initial shape starts below the ground (lowest y = " +
                         std::to_string(x.row(1).minCoeff()) + " m); place it on the ground");
}

std::string describe_step(const Model& model, double dt, IntegratorKind kind) {
    std::ostringstream out;
    const double stable = kind == IntegratorKind::explicit_ ? estimate_explicit_stable_step(model)
                                                            : estimate_stable_step(model);
    out << " (dt = " << dt << " s; the estimated largest stable step for these constants is "
        << stable << " s";
    if (dt > 0.5 * stable) out << ": try --dt " << 0.25 * stable;
    out << ")";
    return out.str();
}

// The flight look-ahead: a copy of the state flown ahead at a coarser step until its centre of
// gravity passes the height no particle can reach the ground from. True when it got there
// before max_time with every particle at least kLookAheadMargin_m above the ground and no sign
// of its own error (SHAKE held, finite, no energy gained beyond the tolerance): then no landing
// comes before the apex, the run would stop at that apex (clear_for_good), and the parabola from
// `state` gives it exactly. A copy whose centre of gravity stops rising below that height is
// refused: after a low flight the ring lands, and the run goes on.
template <class Stepper>
bool no_landing_before_the_apex(const RunContext& run, const RunOptions& options,
                                const RingState& state, Stepper& copy, RingState& copy_state,
                                long& steps, SelfClearance& clearance) {
    const Model& model = run.model;
    const double dt = kLookAheadStepFactor * *options.dt_s;
    copy_state = state;
    copy.set_self_contact(options.self_contact, options.watch_self_clearance);
    copy.prepare(model, copy_state);
    const double energy_limit =
        copy.energy(model, copy_state).total() + options.energy_growth_tolerance * run.energy_scale;
    while (true) {
        const StepReport report = copy.step(model, dt, copy_state);
        ++steps;
        clearance.note(report.self_distance_m, report.self_contact);
        if (!step_failure(report, copy_state).empty() || report.contact.contacts > 0) return false;
        if (copy_state.position.row(1).minCoeff() < kLookAheadMargin_m) return false;
        if (copy.energy(model, copy_state).total() > energy_limit) return false;
        if (rate_up(model, copy_state.velocity) <= 0) return false;  // a low flight: it lands
        if (centre(model, copy_state.position).y() > run.clear_height) return true;
        if (copy_state.time_s >= options.max_time_s) return false;
    }
}

// What the run loop watches from step to step beyond the state: contacts and flights, the
// ground's impulse, the energy balance, the strip's clearance.
struct RunWatch {
    double last_contact_time_s = -1;  // none yet
    double release_x_m = 0;           // the centre of gravity's x at release
    bool was_in_contact = true;
    // The start of the current flight: the centre of gravity's velocity and the ring's spin at
    // its first step without contact.
    Eigen::Vector2d flight_velocity = Eigen::Vector2d::Zero();
    double flight_spin_rad_per_s = 0;
    bool looked_ahead = false;  // this flight (once a flight)
    bool apex_in_flight = false;
    double impulse_Ns = 0;
    double worst_strain = 0;
    double ledger_start_J = 0;  // E_0 in the ledger's terms, known after the first step
    double residual = 0;        // the ledger's imbalance so far, fraction of the energy scale
    SelfClearance clearance;
};

// The outcome's fields known at release.
Outcome start_outcome(const Model& model, const RunOptions& options, const RingState& state,
                      const StateEnergy& initial) {
    Outcome outcome;
    outcome.dt_s = *options.dt_s;
    outcome.integrator = integrator_name(options.integrator);
    outcome.particles = model.particles;
    outcome.stored_energy_J = initial.bending_J;
    outcome.ring_mass_kg = model.total_mass();
    outcome.uniform_ring = model.uniform;
    outcome.start_height_m = centre(model, state.position).y();
    outcome.apex_height_m = outcome.start_height_m;
    return outcome;
}

// Marks the run unstable, saying why, when and what step might do.
void fail(Outcome& outcome, const std::string& why, const Model& model, const RunOptions& options,
          const RingState& state) {
    outcome.status = RunStatus::unstable;
    std::ostringstream out;
    out << why << " at t = " << state.time_s << " s after " << outcome.steps << " steps"
        << describe_step(model, *options.dt_s, options.integrator);
    outcome.message = out.str();
}

// The recording's rows and frames, when one is asked for.
void record(Recording* recording, const Model& model, const RingState& state, double dt,
            const ContactStep& contact, const StateEnergy& energy, const RunWatch& watch) {
    if (!recording) return;
    SeriesRow row;
    row.time_s = state.time_s;
    row.cog_height_m = centre(model, state.position).y();
    row.cog_velocity_m_per_s = rate_up(model, state.velocity);
    row.normal_force_N = state.time_s > 0 ? contact.normal_impulse_Ns / dt : 0.0;
    row.impulse_Ns = watch.impulse_Ns;
    row.contacts = contact.contacts;
    row.energy = energy;
    row.dissipated = state.ledger.dissipated;
    row.energy_residual = watch.residual;
    recording->series.push_back(row);
    recording->frame_times_s.push_back(state.time_s);
    recording->frames.push_back(state.position);
}

// Why the step just taken cannot be trusted (the step's own failure, or, every 16 steps, edge
// lengths drifted past the tolerance), or empty.
std::string broken_step(const Model& model, const RunOptions& options, const StepReport& report,
                        const RingState& state, long steps, RunWatch& watch) {
    if (std::string why = step_failure(report, state); !why.empty()) return why;
    if (steps % 16 != 0) return {};
    watch.worst_strain = std::max(watch.worst_strain, max_edge_strain(model, state.position));
    if (watch.worst_strain > options.edge_strain_tolerance)
        return "edge lengths drifted by " + std::to_string(watch.worst_strain);
    return {};
}

// The contact of the step just taken: the last contact, the start of a flight, the ground's
// impulse and peak force. Returns whether any particle touches the ground.
bool watch_contact(const Model& model, const StepReport& report, const RingState& state,
                   double dt, RunWatch& watch, Outcome& outcome) {
    const bool in_contact = report.contact.contacts > 0;
    if (in_contact) {
        watch.last_contact_time_s = state.time_s;
        watch.looked_ahead = false;  // a new flight gets a new look
    }
    if (!in_contact && watch.was_in_contact) {
        watch.flight_velocity = centre(model, state.velocity);
        watch.flight_spin_rad_per_s = spin_rate(state.position, state.velocity, model.unequal_masses());
    }
    watch.was_in_contact = in_contact;
    watch.impulse_Ns += report.contact.normal_impulse_Ns;
    outcome.peak_ground_force_N = std::max(outcome.peak_ground_force_N, report.contact.normal_impulse_Ns / dt);
    return in_contact;
}

// The energy balance after the step (the ledger's terms), or why it shows energy from nowhere.
std::string unbalanced_energy(const RunContext& run, const RunOptions& options, const Ledger& ledger,
                              double stored_energy_J, long steps, RunWatch& watch, Outcome& outcome) {
    if (steps == 1) watch.ledger_start_J = ledger.energy_J;
    watch.residual = (ledger.energy_J + ledger.dissipated.total() - ledger.constraint_work_J -
                      watch.ledger_start_J) /
                     run.energy_scale;
    outcome.max_energy_residual = std::max(outcome.max_energy_residual, std::abs(watch.residual));
    outcome.max_energy_gain = std::max(outcome.max_energy_gain, watch.residual);
    if (watch.residual <= options.energy_growth_tolerance) return {};
    std::ostringstream why;
    why << "the energy grew by " << watch.residual * 100 << " % of the "
        << (run.energy_scale == stored_energy_J ? "stored energy" : "energy scale M g R / 100")
        << " with no source";
    return why.str();
}

// The take-off's direction and spin, from the start of the current flight.
void note_flight_start(const RunWatch& watch, Outcome& outcome) {
    outcome.takeoff_angle_deg =
        std::atan2(watch.flight_velocity.x(), watch.flight_velocity.y()) * 180 / kPi;
    outcome.takeoff_spin_rad_per_s = watch.flight_spin_rad_per_s;
}

// The highest centre of gravity so far.
void watch_apex(const Model& model, const RingState& state, bool in_contact, RunWatch& watch,
                Outcome& outcome) {
    const double height = centre(model, state.position).y();
    if (height <= outcome.apex_height_m) return;
    outcome.apex_height_m = height;
    outcome.apex_time_s = state.time_s;
    outcome.horizontal_displacement_m = centre(model, state.position).x() - watch.release_x_m;
    watch.apex_in_flight = !in_contact;
    if (!watch.apex_in_flight) return;
    outcome.takeoff_time_s = watch.last_contact_time_s;
    outcome.ground_impulse_Ns = watch.impulse_Ns;
    note_flight_start(watch, outcome);
}

// In flight, rising: the apex of the parabola from here, exact whatever the ring's vibration
// does (the internal forces sum to zero).
void take_ballistic_apex(const RunContext& run, const RingState& state, RunWatch& watch,
                         Outcome& outcome) {
    const Model& model = run.model;
    const double height = centre(model, state.position).y();
    const double rising = rate_up(model, state.velocity);
    const double apex = height + rising * rising / (2 * run.gravity);
    if (apex <= outcome.apex_height_m) return;
    outcome.apex_height_m = apex;
    outcome.apex_time_s = state.time_s + rising / run.gravity;
    watch.apex_in_flight = true;
    outcome.takeoff_time_s = watch.last_contact_time_s;
    outcome.ground_impulse_Ns = watch.impulse_Ns;
    // The horizontal motion is uniform in flight: x at the apex from x and vx now.
    outcome.horizontal_displacement_m = centre(model, state.position).x() +
                                        rate_sideways(model, state.velocity) * rising / run.gravity -
                                        watch.release_x_m;
    note_flight_start(watch, outcome);
}

// The flight look-ahead's copy of the integrator and the state, kept for the run.
template <class Stepper>
struct LookAhead {
    bool allowed = false;  // RunOptions::look_ahead, not --full, not recording
    Stepper stepper;
    RingState state;
};

// The stop rules in order, after the step: why the run stops here, or nothing.
template <class Stepper>
std::optional<std::string> stop_rule(const RunContext& run, const RunOptions& options,
                                     const RingState& state, const StateEnergy& energy,
                                     bool in_contact, LookAhead<Stepper>& look_ahead,
                                     RunWatch& watch, Outcome& outcome) {
    const double height = centre(run.model, state.position).y();
    const double rising = rate_up(run.model, state.velocity);
    if (clear_for_good(run, in_contact, height)) {
        if (!options.full && rising > 0) {
            take_ballistic_apex(run, state, watch, outcome);
            return "apex from the ballistic flight";
        }
        if (rising <= 0) return "apex reached in flight";
    }
    if (look_ahead.allowed && !watch.looked_ahead && worth_a_look_ahead(run, in_contact, state)) {
        watch.looked_ahead = true;
        SelfClearance ahead;
        if (no_landing_before_the_apex(run, options, state, look_ahead.stepper, look_ahead.state,
                                       outcome.look_ahead_steps, ahead)) {
            watch.clearance.add(ahead);  // the run ends here: the copy flew the rest
            take_ballistic_apex(run, state, watch, outcome);
            return "apex from the ballistic flight, a look-ahead having found no landing";
        }
    }
    if (energy_spent(run, energy, outcome.apex_height_m))
        return "the remaining energy cannot lift the ring higher";
    return std::nullopt;
}

// The outcome's fields known at the end: take-off, clearance, the energy balance, conversion.
void finish_outcome(const RunContext& run, const RingState& state, const StateEnergy& initial,
                    const RunWatch& watch, Outcome& outcome) {
    const Model& model = run.model;
    if (outcome.stop_reason.empty() && outcome.status == RunStatus::ok) outcome.stop_reason = "time limit";
    outcome.took_off = watch.apex_in_flight && watch.last_contact_time_s >= 0;
    if (!outcome.took_off) {
        outcome.takeoff_time_s = 0;
        outcome.ground_impulse_Ns = watch.impulse_Ns;
        outcome.takeoff_angle_deg = 0;
        outcome.takeoff_spin_rad_per_s = 0;
    }
    outcome.min_self_clearance_m = watch.clearance.min_distance_m - model.constants.strip_thickness_m;
    outcome.self_contact = watch.clearance.contact || outcome.min_self_clearance_m < 0;
    outcome.final_energy = state_energy(model, state);
    const Ledger& ledger = state.ledger;
    outcome.dissipated = ledger.dissipated;
    outcome.constraint_work_J = ledger.constraint_work_J;
    outcome.energy_error =
        (ledger.energy_J + ledger.dissipated.total() - watch.ledger_start_J) / run.energy_scale;
    outcome.energy_residual = outcome.energy_error - ledger.constraint_work_J / run.energy_scale;
    outcome.max_edge_strain = std::max(watch.worst_strain, max_edge_strain(model, state.position));
    outcome.simulated_time_s = state.time_s;
    if (initial.bending_J > 0) {
        outcome.conversion =
            model.weight_N() * (outcome.apex_height_m - outcome.start_height_m) / initial.bending_J;
        outcome.conversion_paper = outcome.apex_height_m * kPaperConversionWeight_N / initial.bending_J;
    }
}

// The run loop: step, check, watch, then ask the stop rules; the outcome says why it stopped.
template <class Stepper>
Outcome run(const Scene& scene, const RunOptions& options, Recording* recording) {
    const auto clock_start = std::chrono::steady_clock::now();
    const Model& model = scene.model;
    const double dt = *options.dt_s;

    RingState state{scene.initial_position, Points::Zero(2, model.particles), 0.0};
    Stepper integrator;
    integrator.set_self_contact(options.self_contact, options.watch_self_clearance);
    integrator.start(model, dt, state);
    RunWatch watch;
    watch.clearance.note(integrator.checked_self_distance(), SelfContactStep{});
    watch.release_x_m = centre(model, state.position).x();
    const StateEnergy initial = state_energy(model, state);
    const RunContext context = run_context(model, initial.bending_J);
    Outcome outcome = start_outcome(model, options, state, initial);
    LookAhead<Stepper> look_ahead;
    look_ahead.allowed = options.look_ahead && !options.full && recording == nullptr;
    if (recording) *recording = Recording{};
    record(recording, model, state, dt, ContactStep{}, initial, watch);

    // A step the integrator knows in advance to be unstable is refused before running.
    if (dt > Stepper::refused_above(model))
        fail(outcome, std::string("the ") + outcome.integrator + " scheme is unstable at this step",
             model, options, state);
    while (outcome.status == RunStatus::ok && state.time_s < options.max_time_s) {
        const StepReport report = integrator.step(model, dt, state);
        ++outcome.steps;
        outcome.solver.add(report.solver);
        watch.clearance.note(report.self_distance_m, report.self_contact);
        if (std::string why = broken_step(model, options, report, state, outcome.steps, watch); !why.empty()) {
            fail(outcome, why, model, options, state);
            break;
        }
        const bool in_contact = watch_contact(model, report, state, dt, watch, outcome);
        const StateEnergy energy = integrator.energy(model, state);
        if (std::string why = unbalanced_energy(context, options, state.ledger, initial.bending_J,
                                                outcome.steps, watch, outcome);
            !why.empty()) {
            fail(outcome, why, model, options, state);
            break;
        }
        if (outcome.steps % options.record_every == 0)
            record(recording, model, state, dt, report.contact, energy, watch);
        watch_apex(model, state, in_contact, watch, outcome);
        if (auto stop = stop_rule(context, options, state, energy, in_contact, look_ahead, watch, outcome)) {
            outcome.stop_reason = *stop;
            break;
        }
    }
    finish_outcome(context, state, initial, watch, outcome);
    if (recording && (recording->series.empty() || recording->series.back().time_s != state.time_s))
        record(recording, model, state, dt, ContactStep{}, outcome.final_energy, watch);
    outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    return outcome;
}

}  // namespace

const char* integrator_name(IntegratorKind kind) {
    return kind == IntegratorKind::explicit_ ? "explicit" : "implicit";
}

Outcome simulate(const Scene& scene, const RunOptions& options, Recording* recording) {
    RunOptions resolved = options;
    if (!resolved.dt_s) {
        if (const std::string why = default_step_refusal(scene.model); !why.empty()) throw InputError(why);
        resolved.dt_s = default_time_step(scene.model);
    }
    validate(scene, resolved);
    if (resolved.integrator == IntegratorKind::explicit_)
        return run<ExplicitIntegrator>(scene, resolved, recording);
    return run<Integrator>(scene, resolved, recording);
}

}  // namespace ringjump
