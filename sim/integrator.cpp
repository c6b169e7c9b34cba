#include "integrator.hpp"

#include "geometry.hpp"

namespace ringjump {

StateEnergy state_energy(const Model& model, const RingState& state) {
    StateEnergy energy;
    energy.kinetic_J = kinetic_energy(model, state.velocity);
    energy.bending_J = bending_energy(model, state.position);
    energy.gravitational_J = model.weight_N() * centre_of_gravity(state.position).y();
    energy.ground_spring_J = ground_spring_energy(model, state.position);
    return energy;
}

StepContext step_context(const Model& model, double dt) {
    return {dt, 0.5 * dt / model.particle_mass_kg, ground_law(model, dt)};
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

void kick(const StepContext& step, const Points& force, Points& v) { v += step.half_kick * force; }

bool drift(const Model& model, const StepContext& step, EdgeConstraints& constraints,
           RingState& state) {
    state.position += step.dt * state.velocity;
    const bool held = constraints.project_positions(model, state.position, state.edge_multipliers);
    if (held) constraints.add_projection(model, state.edge_multipliers, 1.0 / step.dt, state.velocity);
    return held;
}

void book_step(const Model& model, const StepContext& step, const ConservativeState& conservative,
               const Points& damper_impulse, const Points& contact_impulse, RingState& state) {
    book(model,
         {step.dt, state.time_s, conservative.potential.potential(), state.drift_velocity,
          state.velocity, conservative.force, damper_impulse, contact_impulse,
          conservative.with_ground_spring ? 0.0 : conservative.potential.ground_spring_J},
         state.ledger);
    state.drift_velocity = state.velocity;
}

void reset_memory(const StepContext& step, const ConservativeState& conservative, RingState& state) {
    const int n = state.particles();
    state.drift_velocity = state.velocity - (step.half_kick * conservative.force);
    state.contact.assign(n, ContactMode::free);
    state.slide_impulse.setZero(n);
    state.edge_multipliers.resize(0);
    const double stage_spring = conservative.with_ground_spring ? 0.0 : conservative.potential.ground_spring_J;
    state.ledger = Ledger{state.time_s, 0.0, Dissipation{}, 0.0, stage_spring};
}

void Integrator::prepare(const Model& model, const RingState& state) {
    conservative_.evaluate(model, state.position);
    constraints_.factorize(model, state.position);
}

void Integrator::start(const Model& model, double dt, RingState& state) {
    prepare(model, state);
    constraints_.project_velocities(model, state.velocity);
    reset_memory(step_context(model, dt), conservative_, state);
}

StepReport Integrator::step(const Model& model, double dt, RingState& state) {
    const StepContext step = step_context(model, dt);
    StepReport report;
    kick(step, conservative_.force, state.velocity);
    const StageReport stage = stage_.apply(model, step.ground, conservative_.geometry, state,
                                           impulse_damper_, impulse_contact_);
    report.contact = stage.contact;
    report.solver = stage.solver;
    report.constraints_held = drift(model, step, constraints_, state);
    book_step(model, step, conservative_, impulse_damper_, impulse_contact_, state);
    prepare(model, state);
    kick(step, conservative_.force, state.velocity);
    constraints_.project_velocities(model, state.velocity);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
