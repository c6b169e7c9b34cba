#include <ringjump/sim/step/explicit_integrator.hpp>

#include <algorithm>
#include <cmath>

#include <ringjump/sim/forces/ground.hpp>

namespace ringjump {

double estimate_explicit_stable_step(const Model& model) {
    // The lightest particle and the strongest damper bound a non-uniform ring's step.
    const double m = model.mass_kg.minCoeff();
    const double b_bend = model.joint_b_bend.maxCoeff();
    double step = estimate_stable_step(model);  // the bending spring, among others
    if (model.b_ground > 0) step = std::min(step, 2 * m / model.b_ground);
    step = std::min(step, 2 * std::sqrt(m / model.k_ground));
    if (b_bend > 0) step = std::min(step, m * model.edge_length_m * model.edge_length_m / (8 * b_bend));
    return step;
}

void ExplicitIntegrator::prepare(const Model& model, const RingState& state) {
    conservative_.evaluate(model, state.position);
    constraints_.factorize(model, state.position);
}

void ExplicitIntegrator::start(const Model& model, double dt, RingState& state) {
    prepare(model, state);
    constraints_.project_velocities(model, state.velocity);
    reset_memory(step_context(model, dt), conservative_, state);
    state.drift_velocity = state.velocity;  // symplectic Euler drifts with the velocity after each kick
}

StepReport ExplicitIntegrator::step(const Model& model, double dt, RingState& state) {
    StepReport report;
    Points& x = state.position;
    Points& v = state.velocity;
    const int n = static_cast<int>(x.cols());

    // Bending dampers at the current rates.
    impulse_damper_.setZero(2, n);
    if (model.b_bend > 0) {
        bending_rates(conservative_.geometry, v, rates_);
        for (int j = 0; j < n; ++j) {
            const double torque_impulse = dt * model.joint_b_bend(j) * rates_(j);
            const TurningGradient& g = conservative_.geometry.gradient[j];
            impulse_damper_.col(wrap(j - 1, n)) -= torque_impulse * g.previous;
            impulse_damper_.col(j) -= torque_impulse * g.self;
            impulse_damper_.col(wrap(j + 1, n)) -= torque_impulse * g.next;
        }
    }
    // Ground dampers of penetrating particles, the Voigt total clamped at zero, then friction
    // with that normal impulse.
    impulse_contact_.setZero(2, n);
    for (int j = 0; j < n; ++j) {
        const double m = model.mass_kg(j);
        const double depth = penetration(x(1, j));
        if (depth <= 0) continue;
        const double spring = model.k_ground * depth;
        const double damper = std::max(-model.b_ground * v(1, j), -spring);
        impulse_contact_(1, j) = dt * damper;
        const double normal_impulse = dt * (spring + damper);
        if (normal_impulse <= 0) continue;
        ++report.contact.contacts;
        report.contact.normal_impulse_Ns += normal_impulse;
        const double vx = v(0, j) + dt * conservative_.force(0, j) / m + impulse_damper_(0, j) / m;
        const double vx_after =
            m * std::abs(vx) <= model.constants.mu_static * normal_impulse
                ? 0.0
                : vx - std::copysign(model.constants.mu_kinetic * normal_impulse / m, vx);
        impulse_contact_(0, j) = m * (vx_after - vx);
    }
    if (model.uniform) {
        const double m = model.particle_mass_kg;
        v += (dt / m) * conservative_.force + (impulse_damper_ + impulse_contact_) / m;
    } else {
        v += (dt * conservative_.force + impulse_damper_ + impulse_contact_) * model.inverse_mass.asDiagonal();
    }

    const StepContext context = step_context(model, dt);
    report.constraints_held = drift(model, context, constraints_, state);
    book_step(model, context, conservative_, impulse_damper_, impulse_contact_, state);
    prepare(model, state);
    constraints_.project_velocities(model, v);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
