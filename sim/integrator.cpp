#include "integrator.hpp"

#include "geometry.hpp"

namespace ringjump {

double kinetic_energy(const Model& model, const Points& v) {
    return 0.5 * model.particle_mass_kg * v.squaredNorm();
}

namespace {

double potential_energy(const Model& model, const Points& x) {
    return bending_energy(model, x) + model.weight_N() * centre_of_gravity(x).y() +
           ground_spring_energy(model, x);
}

}  // namespace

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

void Integrator::start(const Model& model, double dt, RingState& state) {
    damper_.reset();
    constraints_.reset();
    conservative_forces(model, state.position, force_);
    potential_J_ = potential_energy(model, state.position);
    constraints_.factorize(model, state.position);
    constraints_.project_velocities(model, state.velocity);
    // Leapfrog's drift velocity half a step before the start.
    drift_in_ = state.velocity - (0.5 * dt / model.particle_mass_kg) * force_;
    ledger_ = Ledger{state.time_s, 0.0, Dissipation{}};
}

StepReport Integrator::step(const Model& model, double dt, RingState& state) {
    StepReport report;
    Points& x = state.position;
    Points& v = state.velocity;
    const double m = model.particle_mass_kg;
    const double half_kick = 0.5 * dt / m;

    v += half_kick * force_;

    before_stage_ = v;
    damper_.apply(model, x, dt, v);
    impulse_damper_ = m * (v - before_stage_);

    before_stage_ = v;
    report.contact = apply_ground_damping_and_friction(model, x, dt, v);
    impulse_contact_ = m * (v - before_stage_);  // row 0 friction, row 1 ground damper

    drift_ = x + dt * v;
    const Points x_start = x;
    x = drift_;
    report.constraints_held = constraints_.project_positions(model, x);
    v += (x - drift_) / dt;

    // Ledger entry for t_n, now that the drift velocity out of x_n is known.
    const Points drift_out = (x - x_start) / dt;
    const Points mean_drift = 0.5 * (drift_in_ + drift_out);
    ledger_.time_s = state.time_s;
    ledger_.energy_J = 0.5 * m * (drift_in_.array() * drift_out.array()).sum() + potential_J_;
    ledger_.dissipated.bending_damper_J -= (impulse_damper_.array() * mean_drift.array()).sum();
    ledger_.dissipated.friction_J -= impulse_contact_.row(0).dot(mean_drift.row(0));
    ledger_.dissipated.ground_damper_J -= impulse_contact_.row(1).dot(mean_drift.row(1));
    // Whatever of the change of drift velocity the forces and stages do not explain came from
    // the constraints (the last velocity projection and this SHAKE).
    const Points constraint_impulse =
        m * (drift_out - drift_in_) - dt * force_ - impulse_damper_ - impulse_contact_;
    ledger_.constraint_work_J += (constraint_impulse.array() * mean_drift.array()).sum();
    drift_in_ = drift_out;

    conservative_forces(model, x, force_);
    potential_J_ = potential_energy(model, x);
    v += half_kick * force_;
    constraints_.factorize(model, x);
    constraints_.project_velocities(model, v);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
