#include <ringjump/sim/step/integrator.hpp>

#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/forces/self_contact.hpp>

namespace ringjump {

StateEnergy state_energy(const Model& model, const RingState& state) {
    StateEnergy energy;
    energy.kinetic_J = kinetic_energy(model, state.velocity);
    energy.bending_J = bending_energy(model, state.position);
    energy.gravitational_J = model.uniform ? model.weight_N() * centre_of_gravity(state.position).y()
                                           : gravitational_energy(model, state.position);
    energy.ground_spring_J = ground_spring_energy(model, state.position);
    energy.self_contact_spring_J = self_contact_energy(model, state.position);
    return energy;
}

StepContext step_context(const Model& model, double dt) {
    return {dt, 0.5 * dt / model.particle_mass_kg, model.uniform ? nullptr : &model.inverse_mass,
            ground_law(model, dt)};
}

void ConservativeState::evaluate(const Model& model, const Points& x) {
    geometry.compute(model, x);
    force.resize(2, x.cols());
    force.row(0).setZero();
    if (model.uniform) force.row(1).setConstant(-model.particle_mass_kg * model.constants.gravity_m_per_s2);
    else force.row(1) = -model.constants.gravity_m_per_s2 * model.mass_kg.transpose();
    add_bending_forces(model, geometry, force);
    if (with_ground_spring) add_ground_spring_forces(model, x, force);
    potential.bending_J = geometry.energy(model);
    potential.gravitational_J =
        model.uniform ? model.weight_N() * x.row(1).mean() : gravitational_energy(model, x);
    potential.ground_spring_J = ground_spring_energy(model, x);
}

StateEnergy ConservativeState::energy(const Model& model, const Points& v) const {
    StateEnergy energy = potential;
    energy.kinetic_J = kinetic_energy(model, v);
    return energy;
}

void kick(const StepContext& step, const Points& force, Points& v) {
    if (!step.inverse_masses) {
        v += step.half_kick * force;
        return;
    }
    const double half_dt = 0.5 * step.dt;
    for (Eigen::Index j = 0; j < v.cols(); ++j) v.col(j) += (half_dt * (*step.inverse_masses)(j)) * force.col(j);
}

bool drift(const Model& model, const StepContext& step, EdgeConstraints& constraints,
           RingState& state) {
    state.position += step.dt * state.velocity;
    const bool held = constraints.project_positions(model, state.position, state.edge_multipliers);
    if (held) constraints.add_projection(model, state.edge_multipliers, 1.0 / step.dt, state.velocity);
    return held;
}

void book_step(const Model& model, const StepContext& step, const ConservativeState& conservative,
               const Points& damper_impulse, const Points& contact_impulse, RingState& state,
               const Points* self_contact_impulse, double self_spring_J) {
    book(model,
         {step.dt, state.time_s, conservative.potential.potential() + self_spring_J,
          state.drift_velocity, state.velocity, conservative.force, damper_impulse,
          contact_impulse,
          conservative.with_ground_spring ? 0.0 : conservative.potential.ground_spring_J,
          self_contact_impulse, self_spring_J},
         state.ledger);
    state.drift_velocity = state.velocity;
}

void reset_memory(const StepContext& step, const ConservativeState& conservative, RingState& state) {
    const int n = state.particles();
    Points half_kick = Points::Zero(2, n);
    kick(step, conservative.force, half_kick);
    state.drift_velocity = state.velocity - half_kick;
    state.contact.assign(n, ContactMode::free);
    state.slide_impulse.setZero(n);
    state.edge_multipliers.resize(0);
    const double stage_spring = conservative.with_ground_spring ? 0.0 : conservative.potential.ground_spring_J;
    state.ledger = Ledger{state.time_s, 0.0, Dissipation{}, 0.0, stage_spring};
}

void Integrator::prepare(const Model& model, const RingState& state) {
    conservative_.evaluate(model, state.position);
    constraints_.factorize(model, state.position);
    if (watch_on_) self_watch_.observe(model, state.position, state.velocity, last_dt_);
    self_spring_J_ = self_contact_on_ ? self_contact_energy(self_contact_law(model, 0.0), self_watch_.pairs()) : 0.0;
}

void Integrator::start(const Model& model, double dt, RingState& state) {
    last_dt_ = dt;
    prepare(model, state);
    constraints_.project_velocities(model, state.velocity);
    reset_memory(step_context(model, dt), conservative_, state);
    state.ledger.self_spring_J = self_spring_J_;
}

StepReport Integrator::step(const Model& model, double dt, RingState& state) {
    const StepContext step = step_context(model, dt);
    last_dt_ = dt;
    StepReport report;
    kick(step, conservative_.force, state.velocity);
    const std::vector<SelfContactPair>& pairs = self_watch_.pairs();
    bool self_acted = false;
    StageReport stage;
    if (self_contact_on_ && !pairs.empty()) {
        // The stage without self-contact, the pairs' answer to it, then the stage again with
        // their impulses, from the same start (self_contact.hpp).
        const std::vector<ContactMode> modes = state.contact;
        const Eigen::VectorXd slide = state.slide_impulse;
        const Points v_minus = state.velocity;
        stage = stage_.apply(model, step.ground, conservative_.geometry, state, impulse_damper_,
                             impulse_contact_);
        const Eigen::VectorXd free_rate = separation_rates(pairs, state.velocity);
        const Eigen::Index count = free_rate.size();
        Eigen::MatrixXd compliance(count, count);
        Points unit(2, state.particles()), answer;
        for (Eigen::Index j = 0; j < count; ++j) {
            unit.setZero();
            add_pair_impulses({pairs[static_cast<std::size_t>(j)]}, Eigen::VectorXd::Ones(1), unit);
            stage_.response(unit, answer);
            compliance.col(j) = separation_rates(pairs, answer);
        }
        const Eigen::VectorXd impulses =
            solve_self_contact(self_contact_law(model, dt), pairs, compliance, free_rate);
        report.self_contact = summarise(impulses);
        if (report.self_contact.pairs > 0) {
            self_acted = true;
            impulse_self_.setZero(2, state.particles());
            add_pair_impulses(pairs, impulses, impulse_self_);
            report.solver.add(stage.solver);
            state.contact = modes;
            state.slide_impulse = slide;
            if (model.uniform) state.velocity = v_minus + impulse_self_ / model.particle_mass_kg;
            else state.velocity = v_minus + impulse_self_ * model.inverse_mass.asDiagonal();
            stage = stage_.apply(model, step.ground, conservative_.geometry, state,
                                 impulse_damper_, impulse_contact_);
        }
    } else {
        stage = stage_.apply(model, step.ground, conservative_.geometry, state, impulse_damper_,
                             impulse_contact_);
    }
    report.contact = stage.contact;
    report.solver.add(stage.solver);
    report.constraints_held = drift(model, step, constraints_, state);
    book_step(model, step, conservative_, impulse_damper_, impulse_contact_, state,
              self_acted ? &impulse_self_ : nullptr, self_spring_J_);
    prepare(model, state);
    report.self_distance_m = self_watch_.checked_distance();
    kick(step, conservative_.force, state.velocity);
    constraints_.project_velocities(model, state.velocity);
    state.time_s += dt;
    return report;
}

}  // namespace ringjump
