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

// The centre of gravity of the positions (or velocities) p, and its velocity's components (a
// uniform ring's: the mean, as it always was).
Eigen::Vector2d centre(const Model& model, const Points& p) { return centre_of_gravity(p, model.unequal_masses()); }
double rate_up(const Model& model, const Points& v) {
    return model.uniform ? v.row(1).mean() : centre(model, v).y();
}
double rate_sideways(const Model& model, const Points& v) {
    return model.uniform ? v.row(0).mean() : centre(model, v).x();
}

// The run's fixed numbers: the scale energies are measured on, and the height above which no
// particle can touch the ground.
struct RunContext {
    const Model& model;
    const RunOptions& options;
    double energy_scale;   // J: the stored energy, at least M g R / 100
    double clear_height;   // m
    double gravity;        // m/s^2
};

RunContext run_context(const Model& model, const RunOptions& options, double stored_energy_J) {
    const double ring_radius = model.circumference_m / (2 * kPi);
    // Residuals are fractions of dU; a ring storing next to nothing is measured against a
    // hundredth of M g R instead (22 uJ for the paper's ring), so rounding is not an instability.
    const double energy_scale = std::max(stored_energy_J, 0.01 * model.weight_N() * ring_radius);
    // Every point of a closed loop of length L lies no higher above its lowest point than its
    // arc distance s from it, nor than L - s; the mean of min(s, L - s) is L/4, so the centre of
    // gravity is at most L/4 above the lowest point (NOTES item 9 gives L/2, the distance bound
    // in any direction; vertically below the centre it is half that). For the paper's ring,
    // 78.5 mm.
    // A non-uniform ring's bound is its own (model.cpp), for its masses.
    return {model, options, energy_scale, model.clear_height_m, model.constants.gravity_m_per_s2};
}

// The stop rules and checks of the run loop, each a question about the state just stepped.

// Why the step cannot be trusted, or empty.
std::string step_failure(const StepReport& report, const RingState& state) {
    if (!report.constraints_held) return "the edge-length constraints could not be restored";
    if (!state.position.allFinite() || !state.velocity.allFinite()) return "the state became non-finite";
    return {};
}

// In flight with the centre of gravity above the height any particle can reach the ground
// from: nothing touches the ground before the apex.
bool clear_for_good(const RunContext& run, bool in_contact, double cog_height_m) {
    return !in_contact && cog_height_m > run.clear_height;
}

// Whatever happens next, the centre of gravity can rise no higher than all the mechanical
// energy allows: the apex so far is the apex.
bool energy_spent(const RunContext& run, const StateEnergy& energy, double apex_m) {
    return energy.total() / run.model.weight_N() <= apex_m;
}

// The whole ring in flight, rising, clear of the ground by the look-ahead's margin, and on a
// parabola that takes its centre of gravity above the height no particle can reach the ground
// from: worth a look ahead (once a flight). A lower flight's apex need not be the run's: the
// ring lands and may jump again, higher (a ring let go can hop at release before its jump).
bool worth_a_look_ahead(const RunContext& run, bool in_contact, const RingState& state) {
    const double rising = rate_up(run.model, state.velocity);
    const double cog_height = centre(run.model, state.position).y();
    return !in_contact && rising > 0 && state.position.row(1).minCoeff() > kLookAheadMargin_m &&
           cog_height + rising * rising / (2 * run.gravity) > run.clear_height;
}

// The flight look-ahead: a copy of the state flown ahead at a coarser step until its centre of
// gravity passes the height no particle can reach the ground from. True when it got there
// before max_time with every particle at least kLookAheadMargin_m above the ground and no sign
// of its own error (SHAKE held, finite, no energy gained beyond the tolerance): then no landing
// comes before the apex, the run would stop at that apex (clear_for_good), and the parabola from
// `state` gives it exactly. A copy whose centre of gravity stops rising below that height is
// refused: after a low flight the ring lands, and the run goes on.
// What the self-contact watch saw over some steps.
struct SelfClearance {
    double min_distance_m = std::numeric_limits<double>::infinity();
    bool contact = false;  // a self-contact force acted
    void note(std::optional<double> distance, const SelfContactStep& step) {
        if (distance) min_distance_m = std::min(min_distance_m, *distance);
        contact |= step.pairs > 0;
    }
    void add(const SelfClearance& other) {
        min_distance_m = std::min(min_distance_m, other.min_distance_m);
        contact |= other.contact;
    }
};

template <class Stepper>
bool no_landing_before_the_apex(const RunContext& run, const RingState& state, Stepper& copy,
                                RingState& copy_state, long& steps, SelfClearance& clearance) {
    const Model& model = run.model;
    const double dt = kLookAheadStepFactor * *run.options.dt_s;
    copy_state = state;
    copy.set_self_contact(run.options.self_contact, run.options.watch_self_clearance);
    copy.prepare(model, copy_state);
    const double energy_limit =
        copy.energy(model, copy_state).total() + run.options.energy_growth_tolerance * run.energy_scale;
    while (true) {
        const StepReport report = copy.step(model, dt, copy_state);
        ++steps;
        clearance.note(report.self_distance_m, report.self_contact);
        if (!step_failure(report, copy_state).empty() || report.contact.contacts > 0) return false;
        if (copy_state.position.row(1).minCoeff() < kLookAheadMargin_m) return false;
        if (copy.energy(model, copy_state).total() > energy_limit) return false;
        if (rate_up(model, copy_state.velocity) <= 0) return false;  // a low flight: it lands
        if (centre(model, copy_state.position).y() > run.clear_height) return true;
        if (copy_state.time_s >= run.options.max_time_s) return false;
    }
}

template <class Stepper>
Outcome run(const Scene& scene, const RunOptions& options, Recording* recording) {
    const auto clock_start = std::chrono::steady_clock::now();
    const Model& model = scene.model;
    const double dt = *options.dt_s;

    RingState state{scene.initial_position, Points::Zero(2, model.particles), 0.0};
    Stepper integrator;
    integrator.set_self_contact(options.self_contact, options.watch_self_clearance);
    integrator.start(model, dt, state);
    SelfClearance clearance;
    clearance.note(integrator.checked_self_distance(), SelfContactStep{});
    double ledger_start = 0;  // E_0 in the ledger's terms, known after the first step

    const StateEnergy initial = state_energy(model, state);
    const RunContext context = run_context(model, options, initial.bending_J);
    Outcome outcome;
    outcome.dt_s = dt;
    outcome.integrator = integrator_name(options.integrator);
    outcome.particles = model.particles;
    outcome.stored_energy_J = initial.bending_J;
    outcome.ring_mass_kg = model.total_mass();
    outcome.uniform_ring = model.uniform;
    outcome.start_height_m = centre(model, state.position).y();
    outcome.apex_height_m = outcome.start_height_m;

    double last_contact_time = -1;  // none yet
    const double release_x = centre(model, state.position).x();
    // The start of the current flight: the centre of gravity's velocity and the ring's spin at
    // the first step without contact.
    bool was_in_contact = true;
    Eigen::Vector2d flight_velocity = Eigen::Vector2d::Zero();
    double flight_spin = 0;
    auto note_flight_start = [&]() {
        outcome.takeoff_angle_deg = std::atan2(flight_velocity.x(), flight_velocity.y()) * 180 / kPi;
        outcome.takeoff_spin_rad_per_s = flight_spin;
    };
    // The flight look-ahead: once per flight, on a copy of the state.
    const bool may_look_ahead = options.look_ahead && !options.full && recording == nullptr;
    bool looked_ahead = false;
    Stepper look_ahead_stepper;
    RingState look_ahead_state;
    bool apex_in_flight = false;
    double impulse = 0;
    double worst_strain = 0;

    double residual = 0;
    auto record = [&](const ContactStep& contact, const StateEnergy& energy) {
        if (!recording) return;
        SeriesRow row;
        row.time_s = state.time_s;
        row.cog_height_m = centre(model, state.position).y();
        row.cog_velocity_m_per_s = rate_up(model, state.velocity);
        row.normal_force_N = state.time_s > 0 ? contact.normal_impulse_Ns / dt : 0.0;
        row.impulse_Ns = impulse;
        row.contacts = contact.contacts;
        row.energy = energy;
        row.dissipated = state.ledger.dissipated;
        row.energy_residual = residual;
        recording->series.push_back(row);
        recording->frame_times_s.push_back(state.time_s);
        recording->frames.push_back(state.position);
    };
    if (recording) *recording = Recording{};
    const bool recording_on = recording != nullptr;
    if (recording_on) record(ContactStep{}, initial);

    // In flight at `height`, rising at `rising`: the apex of the parabola.
    auto take_ballistic_apex = [&](double height, double rising) {
        const double apex = height + rising * rising / (2 * context.gravity);
        if (apex <= outcome.apex_height_m) return;
        outcome.apex_height_m = apex;
        outcome.apex_time_s = state.time_s + rising / context.gravity;
        apex_in_flight = true;
        outcome.takeoff_time_s = last_contact_time;
        outcome.ground_impulse_Ns = impulse;
        // The horizontal motion is uniform in flight: x at the apex from x and vx now.
        outcome.horizontal_displacement_m = centre(model, state.position).x() +
                                            rate_sideways(model, state.velocity) * rising / context.gravity - release_x;
        note_flight_start();
    };

    auto fail = [&](const std::string& why) {
        outcome.status = RunStatus::unstable;
        std::ostringstream out;
        out << why << " at t = " << state.time_s << " s after " << outcome.steps << " steps"
            << describe_step(model, dt, options.integrator);
        outcome.message = out.str();
    };

    // A step the integrator knows in advance to be unstable is refused before running.
    const bool refused = dt > Stepper::refused_above(model);
    if (refused) fail(std::string("the ") + outcome.integrator + " scheme is unstable at this step");

    while (!refused && state.time_s < options.max_time_s) {
        const StepReport report = integrator.step(model, dt, state);
        ++outcome.steps;
        outcome.solver.add(report.solver);
        clearance.note(report.self_distance_m, report.self_contact);
        if (const std::string why = step_failure(report, state); !why.empty()) {
            fail(why);
            break;
        }
        if (outcome.steps % 16 == 0) {
            worst_strain = std::max(worst_strain, max_edge_strain(model, state.position));
            if (worst_strain > options.edge_strain_tolerance) {
                fail("edge lengths drifted by " + std::to_string(worst_strain));
                break;
            }
        }
        const bool in_contact = report.contact.contacts > 0;
        if (in_contact) last_contact_time = state.time_s;
        if (!in_contact && was_in_contact) {
            flight_velocity = centre(model, state.velocity);
            flight_spin = spin_rate(state.position, state.velocity, model.unequal_masses());
        }
        was_in_contact = in_contact;
        impulse += report.contact.normal_impulse_Ns;
        outcome.peak_ground_force_N =
            std::max(outcome.peak_ground_force_N, report.contact.normal_impulse_Ns / dt);

        const StateEnergy energy = integrator.energy(model, state);
        const Ledger& ledger = state.ledger;
        if (outcome.steps == 1) ledger_start = ledger.energy_J;
        residual = (ledger.energy_J + ledger.dissipated.total() - ledger.constraint_work_J -
                    ledger_start) /
                   context.energy_scale;
        outcome.max_energy_residual = std::max(outcome.max_energy_residual, std::abs(residual));
        outcome.max_energy_gain = std::max(outcome.max_energy_gain, residual);
        if (residual > options.energy_growth_tolerance) {
            std::ostringstream why;
            why << "the energy grew by " << residual * 100 << " % of the "
                << (context.energy_scale == initial.bending_J ? "stored energy"
                                                               : "energy scale M g R / 100")
                << " with no source";
            fail(why.str());
            break;
        }
        if (recording_on && outcome.steps % options.record_every == 0) record(report.contact, energy);

        const double height = centre(model, state.position).y();
        if (height > outcome.apex_height_m) {
            outcome.apex_height_m = height;
            outcome.apex_time_s = state.time_s;
            outcome.horizontal_displacement_m = centre(model, state.position).x() - release_x;
            apex_in_flight = !in_contact;
            if (apex_in_flight) {
                outcome.takeoff_time_s = last_contact_time;
                outcome.ground_impulse_Ns = impulse;
                note_flight_start();
            }
        }
        const double rising = rate_up(model, state.velocity);
        if (clear_for_good(context, in_contact, height)) {
            // The centre of gravity only rises until the apex, on a parabola whatever the ring's
            // vibration does (the internal forces sum to zero): the apex is exact from here.
            if (!options.full && rising > 0) {
                take_ballistic_apex(height, rising);
                outcome.stop_reason = "apex from the ballistic flight";
                break;
            }
            if (rising <= 0) {
                outcome.stop_reason = "apex reached in flight";
                break;
            }
        }
        if (in_contact) looked_ahead = false;  // a new flight gets a new look
        if (may_look_ahead && !looked_ahead && worth_a_look_ahead(context, in_contact, state)) {
            looked_ahead = true;
            SelfClearance ahead;
            if (no_landing_before_the_apex(context, state, look_ahead_stepper, look_ahead_state,
                                           outcome.look_ahead_steps, ahead)) {
                clearance.add(ahead);  // the run ends here: the copy flew the rest
                take_ballistic_apex(height, rising);
                outcome.stop_reason = "apex from the ballistic flight, a look-ahead having found "
                                      "no landing";
                break;
            }
        }
        if (energy_spent(context, energy, outcome.apex_height_m)) {
            outcome.stop_reason = "the remaining energy cannot lift the ring higher";
            break;
        }
    }
    if (outcome.stop_reason.empty() && outcome.status == RunStatus::ok)
        outcome.stop_reason = "time limit";

    outcome.took_off = apex_in_flight && last_contact_time >= 0;
    if (!outcome.took_off) {
        outcome.takeoff_time_s = 0;
        outcome.ground_impulse_Ns = impulse;
        outcome.takeoff_angle_deg = 0;
        outcome.takeoff_spin_rad_per_s = 0;
    }
    const double thickness = model.constants.strip_thickness_m;
    outcome.min_self_clearance_m = clearance.min_distance_m - thickness;
    outcome.self_contact = clearance.contact || outcome.min_self_clearance_m < 0;
    outcome.final_energy = state_energy(model, state);
    const Ledger& ledger = state.ledger;
    outcome.dissipated = ledger.dissipated;
    outcome.constraint_work_J = ledger.constraint_work_J;
    outcome.energy_error =
        (ledger.energy_J + ledger.dissipated.total() - ledger_start) / context.energy_scale;
    outcome.energy_residual = outcome.energy_error - ledger.constraint_work_J / context.energy_scale;
    outcome.max_edge_strain = std::max(worst_strain, max_edge_strain(model, state.position));
    outcome.simulated_time_s = state.time_s;
    if (initial.bending_J > 0) {
        outcome.conversion =
            model.weight_N() * (outcome.apex_height_m - outcome.start_height_m) / initial.bending_J;
        outcome.conversion_paper =
            outcome.apex_height_m * kPaperConversionWeight_N / initial.bending_J;
    }
    if (recording_on && (recording->series.empty() ||
                         recording->series.back().time_s != state.time_s))
        record(ContactStep{}, outcome.final_energy);
    outcome.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    return outcome;
}

}  // namespace

const char* integrator_name(IntegratorKind kind) {
    return kind == IntegratorKind::explicit_ ? "explicit" : "implicit";
}

namespace {

// The bending constants the step rules bound a ring by: its stiffest turning on its lightest
// particle, the mean of its turnings' damping times b_bend / k_bend (the jump's energy is in
// modes of the whole ring; a short stiff segment's own modes carry little of it: the servo of
// ring-paper-servo-battery, at a quarter of the damping time, is within 4e-4 at the default step)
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

Outcome simulate(const Scene& scene, const RunOptions& options, Recording* recording) {
    RunOptions resolved = options;
    if (!resolved.dt_s) resolved.dt_s = default_time_step(scene.model);
    validate(scene, resolved);
    if (resolved.integrator == IntegratorKind::explicit_)
        return run<ExplicitIntegrator>(scene, resolved, recording);
    return run<Integrator>(scene, resolved, recording);
}

}  // namespace ringjump
