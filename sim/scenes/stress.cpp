#include <ringjump/sim/scenes/stress.hpp>

#include <cmath>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/step/integrator.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

namespace ringjump {

std::string StressCase::describe() const {
    std::ostringstream out;
    out << "N = " << particles << ", k_ground = " << constants.ground_stiffness_N_per_m
        << ", b_ground = " << constants.ground_damping_Ns_per_m << ", mu = "
        << constants.mu_static << "/" << constants.mu_kinetic << ", b_bend(64) = "
        << constants.bend_damping_Nm2s / (kPi * constants.diameter_m / 64)
        << ", dU = " << shape.stored_energy_J << " J, dt = " << options.dt_s.value_or(0) << " s";
    for (const RingSegment& s : constants.segments)
        out << ", a segment " << s.from << "-" << s.to << " (rigidity x " << s.rigidity_factor
            << ", damping x " << s.damping_factor << ", mass x " << s.mass_factor << ")";
    for (const PointPayload& p : constants.payloads) out << ", a payload of " << p.mass_kg << " kg at " << p.at;
    return out.str();
}

StressCase random_stress_case(std::mt19937& random, int max_particles, bool nonuniform_rings) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    StressCase c;
    const int counts[6] = {16, 32, 64, 128, 256, 512};
    const double weights[6] = {0.2, 0.25, 0.3, 0.15, 0.07, 0.03};
    double pick = unit(random), sum = 0;
    for (int i = 0; i < 6; ++i) {
        sum += weights[i];
        if (pick <= sum || i == 5) {
            c.particles = counts[i];
            break;
        }
    }
    c.particles = std::min(c.particles, max_particles);
    c.constants.ground_stiffness_N_per_m = std::pow(10.0, 4 + 5 * unit(random));
    c.constants.ground_damping_Ns_per_m = unit(random) < 0.2 ? 0.0 : std::pow(10.0, 4 * unit(random));
    c.constants.mu_static = 2 * unit(random);
    c.constants.mu_kinetic = c.constants.mu_static * unit(random);
    const double b_bend_64 = unit(random) < 0.2 ? 0.0 : std::pow(10.0, -7 + 4 * unit(random));
    c.constants.bend_damping_Nm2s = b_bend_64 * kPi * c.constants.diameter_m / 64;

    c.shape.profile.basis = CurvatureProfile::Basis::fourier;
    for (int n = 2; n <= 6; ++n) {
        c.shape.profile.cosines.push_back((2 * unit(random) - 1) / n);
        c.shape.profile.sines.push_back((2 * unit(random) - 1) / n);
    }
    c.shape.stored_energy_J = 0.005 + 0.195 * unit(random);
    // Asked for, a third of the rings are not uniform: a stretch 0.1 to 10 times as stiff, damped
    // and heavy as the strip over 2-30 % of it, and a payload of up to twice the strip's mass.
    if (nonuniform_rings && unit(random) < 1.0 / 3) {
        RingSegment segment;
        segment.from = unit(random);
        segment.to = std::fmod(segment.from + 0.02 + 0.28 * unit(random), 1.0);
        segment.rigidity_factor = std::pow(10.0, 2 * unit(random) - 1);
        segment.damping_factor = std::pow(10.0, 2 * unit(random) - 1);
        segment.mass_factor = std::pow(10.0, 2 * unit(random) - 1);
        c.constants.segments.push_back(segment);
        c.constants.payloads.push_back({unit(random), 2 * c.constants.mass_kg * unit(random) + 1e-6});
    }
    const Model model = make_model(c.constants, c.particles);
    c.options.dt_s = std::min(kDefaultTimeStep_s, 0.5 * estimate_stable_step(model));
    // Bounded work per case: at most 20000 steps or 50 ms of simulated time.
    c.options.max_time_s = std::min(0.05, 20000 * *c.options.dt_s);
    return c;
}

const char* verdict_name(StressVerdict verdict) {
    switch (verdict) {
        case StressVerdict::finite: return "finite";
        case StressVerdict::finite_lossy: return "finite, numerically lossy";
        case StressVerdict::unstable: return "unstable (reported)";
        case StressVerdict::invalid_shape: return "no valid shape";
        case StressVerdict::failed: return "FAILED";
    }
    return "?";
}

namespace {

bool all_finite(const Outcome& o) {
    for (double v : {o.apex_height_m, o.apex_time_s, o.start_height_m, o.takeoff_time_s,
                     o.stored_energy_J, o.conversion, o.conversion_paper, o.ground_impulse_Ns,
                     o.peak_ground_force_N, o.energy_residual, o.energy_error,
                     o.max_energy_residual, o.max_edge_strain, o.final_energy.total(),
                     o.dissipated.total()})
        if (!std::isfinite(v)) return false;
    return true;
}

}  // namespace

StressResult run_stress_case(const StressCase& c) {
    StressResult result;
    try {
        const Model model = make_model(c.constants, c.particles);
        ShapeSpec spec = c.shape;
        ShapeResult shape = build_shape(model, spec);
        for (int attempt = 0; attempt < 6 && !shape.validity.valid(); ++attempt) {
            spec.stored_energy_J *= 0.5;
            shape = build_shape(model, spec);
        }
        if (!shape.validity.valid()) {
            result.verdict = StressVerdict::invalid_shape;
            result.message = shape.validity.problems();
            return result;
        }
        result.outcome = simulate({model, shape.position}, c.options);
        if (result.outcome.status == RunStatus::unstable) {
            result.verdict = StressVerdict::unstable;
            result.message = result.outcome.message;
        } else if (!all_finite(result.outcome)) {
            result.message = "non-finite number in the outcome";
        } else if (result.outcome.max_energy_gain > c.options.energy_growth_tolerance) {
            result.message = "energy gained beyond the tolerance without a report";
        } else if (result.outcome.max_energy_residual > c.options.energy_growth_tolerance) {
            result.verdict = StressVerdict::finite_lossy;
            result.message = c.describe();
        } else {
            result.verdict = StressVerdict::finite;
        }
    } catch (const std::exception& e) {
        result.message = std::string("exception: ") + e.what();
    }
    return result;
}

LongRunDrift undamped_long_run(int particles, double seconds, double dt, bool bouncing) {
    PhysicalConstants c;
    c.bend_damping_Nm2s = 0;
    c.ground_damping_Ns_per_m = 0;
    c.mu_static = c.mu_kinetic = 0;
    const Model model = make_model(c, particles);
    RingState state{oval_shape(model, 0.02), Points::Zero(2, particles), 0.0};
    if (bouncing) {
        state.position.row(1).array() += 0.02;  // dropped from 2 cm
    } else {  // thrown up to come back down after `seconds`
        state.position.row(1).array() += 1.0;
        state.velocity.row(1).setConstant(0.5 * c.gravity_m_per_s2 * seconds);
    }
    Integrator integrator;
    integrator.start(model, dt, state);
    LongRunDrift drift;
    const long steps = std::lround(seconds / dt);
    double start = 0;
    const double total = integrator.energy(model, state).total();
    const double whole_start = total;
    for (long n = 1; n <= steps; ++n) {
        integrator.step(model, dt, state);
        const Ledger& ledger = state.ledger;
        if (n == 1) start = ledger.energy_J;
        const double imbalance = std::abs(ledger.energy_J - ledger.constraint_work_J - start) / total;
        const double whole = std::abs(integrator.energy(model, state).total() - whole_start) / total;
        if (n <= steps / 10) {
            drift.early = std::max(drift.early, imbalance);
            drift.whole_step_early = std::max(drift.whole_step_early, whole);
        }
        if (n > steps - steps / 10) {
            drift.late = std::max(drift.late, imbalance);
            drift.whole_step_late = std::max(drift.whole_step_late, whole);
        }
    }
    drift.steps = steps;
    return drift;
}

}  // namespace ringjump
