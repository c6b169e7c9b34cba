#include "integrator.hpp"

#include "geometry.hpp"

namespace ringjump {

double kinetic_energy(const Model& model, const Points& v) {
    return 0.5 * model.particle_mass_kg * v.squaredNorm();
}

StateEnergy state_energy(const Model& model, const RingState& state) {
    StateEnergy energy;
    energy.kinetic_J = kinetic_energy(model, state.velocity);
    energy.bending_J = bending_energy(model, state.position);
    energy.gravitational_J = model.weight_N() * centre_of_gravity(state.position).y();
    energy.ground_spring_J = ground_spring_energy(model, state.position);
    return energy;
}

void conservative_forces(const Model& model, const Points& x, Points& force) {
    force.setZero(2, x.cols());
    force.row(1).setConstant(-model.particle_mass_kg * model.constants.gravity_m_per_s2);
    add_bending_forces(model, x, force);
    add_ground_spring_forces(model, x, force);
}

void Integrator::evaluate_forces(const Model& model, const Points& x) {
    geometry_.compute(model, x);
    force_.resize(2, x.cols());
    force_.row(0).setZero();
    force_.row(1).setConstant(-model.particle_mass_kg * model.constants.gravity_m_per_s2);
    add_bending_forces(model, geometry_, force_);
    add_ground_spring_forces(model, x, force_);
    potential_.bending_J = geometry_.energy(model);
    potential_.gravitational_J = model.weight_N() * x.row(1).mean();
    potential_.ground_spring_J = ground_spring_energy(model, x);
}

StateEnergy Integrator::energy(const Model& model, const RingState& state) const {
    StateEnergy energy = potential_;
    energy.kinetic_J = kinetic_energy(model, state.velocity);
    return energy;
}

void Integrator::start(const Model& model, double dt, RingState& state) {
    evaluate_forces(model, state.position);
    constraints_.factorize(model, state.position);
    constraints_.project_velocities(model, state.velocity);
    // Leapfrog's drift velocity half a step before the start.
    drift_in_ = state.velocity - (0.5 * dt / model.particle_mass_kg) * force_;
    ledger_ = Ledger{state.time_s, 0.0, Dissipation{}, 0.0};
}

StepReport Integrator::step(const Model& model, double dt, RingState& state) {
    StepReport report;
    Points& x = state.position;
    Points& v = state.velocity;
    const int n = static_cast<int>(x.cols());
    const double m = model.particle_mass_kg;
    const double half_kick = 0.5 * dt / m;

    v += half_kick * force_;

    before_stage_ = v;
    damper_.apply(model, geometry_, dt, v);
    impulse_damper_ = m * (v - before_stage_);

    before_stage_ = v;
    report.contact = apply_ground_damping_and_friction(model, x, dt, v);
    impulse_contact_ = m * (v - before_stage_);  // row 0 friction, row 1 ground damper

    start_ = x;
    drift_ = x + dt * v;
    x = drift_;
    report.constraints_held = constraints_.project_positions(model, x);
    v += (x - drift_) / dt;

    // Ledger entry for t_n, now that the drift velocity out of x_n is known.
    drift_out_ = (x - start_) / dt;
    double kinetic = 0, damper = 0, friction = 0, ground = 0, constraint = 0;
    for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d mean_drift = 0.5 * (drift_in_.col(j) + drift_out_.col(j));
        kinetic += drift_in_.col(j).dot(drift_out_.col(j));
        damper += impulse_damper_.col(j).dot(mean_drift);
        friction += impulse_contact_(0, j) * mean_drift.x();
        ground += impulse_contact_(1, j) * mean_drift.y();
        // Whatever of the change of drift velocity the forces and stages do not explain came
        // from the constraints (the last velocity projection and this SHAKE).
        const Eigen::Vector2d constraint_impulse =
            m * (drift_out_.col(j) - drift_in_.col(j)) - dt * force_.col(j) -
            impulse_damper_.col(j) - impulse_contact_.col(j);
        constraint += constraint_impulse.dot(mean_drift);
    }
    ledger_.time_s = state.time_s;
    ledger_.energy_J = 0.5 * m * kinetic + potential_.potential();
    ledger_.dissipated.bending_damper_J -= damper;
    ledger_.dissipated.friction_J -= friction;
    ledger_.dissipated.ground_damper_J -= ground;
    ledger_.constraint_work_J += constraint;
    drift_in_.swap(drift_out_);

    evaluate_forces(model, x);
    v += half_kick * force_;
    constraints_.factorize(model, x);
    constraints_.project_velocities(model, v);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
