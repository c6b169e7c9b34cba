#include <ringjump/sim/model/ledger.hpp>

namespace ringjump {

double kinetic_energy(const Model& model, const Points& v) {
    if (model.uniform) return 0.5 * model.particle_mass_kg * v.squaredNorm();
    return 0.5 * v.colwise().squaredNorm().dot(model.mass_kg.transpose());
}

double gravitational_energy(const Model& model, const Points& x) {
    return model.constants.gravity_m_per_s2 * x.row(1).dot(model.mass_kg.transpose());
}

void book(const Model& model, const StepBooking& step, Ledger& ledger) {
    const double dt = step.dt;
    const Points &in = step.drift_in, &out = step.drift_out, &force = step.conservative_force;
    const Points &damper_impulse = step.damper_impulse, &contact_impulse = step.contact_impulse;
    // twice_kinetic: sum of m |u+|^2 - dt F . u+, twice E_n's kinetic part.
    double twice_kinetic = 0, damper = 0, friction = 0, ground = 0, constraint = 0, self = 0;
    const Points* self_impulse = step.self_contact_impulse;
    for (int j = 0; j < in.cols(); ++j) {
        const double m = model.mass_kg(j);
        const Eigen::Vector2d mean_drift = 0.5 * (in.col(j) + out.col(j));
        twice_kinetic += m * out.col(j).squaredNorm() - dt * force.col(j).dot(out.col(j));
        damper += damper_impulse.col(j).dot(mean_drift);
        friction += contact_impulse(0, j) * mean_drift.x();
        ground += contact_impulse(1, j) * mean_drift.y();
        const Eigen::Vector2d constraint_impulse = m * (out.col(j) - in.col(j)) -
                                                   dt * force.col(j) - damper_impulse.col(j) -
                                                   contact_impulse.col(j);
        if (self_impulse) {
            self += self_impulse->col(j).dot(mean_drift);
            constraint -= self_impulse->col(j).dot(mean_drift);
        }
        constraint += constraint_impulse.dot(mean_drift);
    }
    ledger.time_s = step.time_s;
    ledger.energy_J = 0.5 * twice_kinetic + step.potential_J;
    ledger.dissipated.bending_damper_J -= damper;
    ledger.dissipated.friction_J -= friction;
    // A ground spring that acts in the velocity stage did part of that stage's work; what it
    // stores is in E_n, so the Voigt element dissipated the rest.
    ledger.dissipated.ground_damper_J -= ground + (step.stage_spring_J - ledger.stage_spring_J);
    ledger.stage_spring_J = step.stage_spring_J;
    // Self-contact likewise: its elements did `self`, their springs store self_spring_J.
    if (self_impulse || step.self_spring_J != ledger.self_spring_J) {
        ledger.dissipated.self_contact_J -= self + (step.self_spring_J - ledger.self_spring_J);
        ledger.self_spring_J = step.self_spring_J;
    }
    ledger.constraint_work_J += constraint;
}

}  // namespace ringjump
