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

void update_ledger(Ledger& ledger, const Model& model, double dt, double time_s,
                   double potential_J, const Points& drift_in, const Points& drift_out,
                   const Points& conservative_force, const Points& damper_impulse,
                   const Points& contact_impulse, double stage_spring_J) {
    const double m = model.particle_mass_kg;
    // twice_kinetic: sum of m |u+|^2 - dt F . u+, twice E_n's kinetic part.
    double twice_kinetic = 0, damper = 0, friction = 0, ground = 0, constraint = 0;
    for (int j = 0; j < drift_in.cols(); ++j) {
        const Eigen::Vector2d mean_drift = 0.5 * (drift_in.col(j) + drift_out.col(j));
        twice_kinetic += m * drift_out.col(j).squaredNorm() -
                         dt * conservative_force.col(j).dot(drift_out.col(j));
        damper += damper_impulse.col(j).dot(mean_drift);
        friction += contact_impulse(0, j) * mean_drift.x();
        ground += contact_impulse(1, j) * mean_drift.y();
        const Eigen::Vector2d constraint_impulse = m * (drift_out.col(j) - drift_in.col(j)) -
                                                   dt * conservative_force.col(j) -
                                                   damper_impulse.col(j) - contact_impulse.col(j);
        constraint += constraint_impulse.dot(mean_drift);
    }
    ledger.time_s = time_s;
    ledger.energy_J = 0.5 * twice_kinetic + potential_J;
    ledger.dissipated.bending_damper_J -= damper;
    ledger.dissipated.friction_J -= friction;
    // A ground spring that acts in the velocity stage did part of that stage's work; what it
    // stores is in E_n, so the Voigt element dissipated the rest.
    ledger.dissipated.ground_damper_J -= ground + (stage_spring_J - ledger.stage_spring_J);
    ledger.stage_spring_J = stage_spring_J;
    ledger.constraint_work_J += constraint;
}

bool drift_and_book(const Model& model, double dt, double time_s, EdgeConstraints& constraints,
                    const ConservativeState& conservative, const Points& damper_impulse,
                    const Points& contact_impulse, Points& x, Points& v, DriftBuffers& drift,
                    Ledger& ledger) {
    x += dt * v;
    const bool held = constraints.project_positions(model, x);
    if (held) constraints.add_projection(model, 1.0 / dt, v);
    drift.out = v;  // (x - start) / dt, without the rounding of that difference
    update_ledger(ledger, model, dt, time_s, conservative.potential.potential(), drift.in,
                  drift.out, conservative.force, damper_impulse, contact_impulse,
                  conservative.with_ground_spring ? 0.0 : conservative.potential.ground_spring_J);
    drift.in.swap(drift.out);
    return held;
}

void ConservativeState::evaluate(const Model& model, const Points& x) {
    geometry.compute(model, x);
    force.resize(2, x.cols());
    force.row(0).setZero();
    force.row(1).setConstant(-model.particle_mass_kg * model.constants.gravity_m_per_s2);
    add_bending_forces(model, geometry, force);
    if (with_ground_spring) add_ground_spring_forces(model, x, force);
    potential.bending_J = geometry.energy(model);
    potential.gravitational_J = model.weight_N() * x.row(1).mean();
    potential.ground_spring_J = ground_spring_energy(model, x);
}

StateEnergy ConservativeState::energy(const Model& model, const Points& v) const {
    StateEnergy energy = potential;
    energy.kinetic_J = kinetic_energy(model, v);
    return energy;
}

void Integrator::start(const Model& model, double dt, RingState& state) {
    stage_.reset();
    conservative_.evaluate(model, state.position);
    constraints_.factorize(model, state.position);
    constraints_.project_velocities(model, state.velocity);
    // Leapfrog's drift velocity half a step before the start.
    drift_.in = state.velocity - (0.5 * dt / model.particle_mass_kg) * conservative_.force;
    ledger_ = Ledger{state.time_s, 0.0, Dissipation{}, 0.0,
                     conservative_.potential.ground_spring_J};
}

StepReport Integrator::step(const Model& model, double dt, RingState& state) {
    StepReport report;
    Points& x = state.position;
    Points& v = state.velocity;
    const double m = model.particle_mass_kg;
    const double half_kick = 0.5 * dt / m;

    v += half_kick * conservative_.force;

    report.contact = stage_.apply(model, x, conservative_.geometry, dt, v, impulse_damper_,
                                  impulse_contact_);

    report.constraints_held =
        drift_and_book(model, dt, state.time_s, constraints_, conservative_, impulse_damper_,
                       impulse_contact_, x, v, drift_, ledger_);

    conservative_.evaluate(model, x);
    v += half_kick * conservative_.force;
    constraints_.factorize(model, x);
    constraints_.project_velocities(model, v);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
