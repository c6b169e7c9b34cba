#include "ground.hpp"

#include <algorithm>
#include <cmath>

namespace ringjump {

double ground_spring_energy(const Model& model, const Points& x) {
    double energy = 0;
    for (int j = 0; j < x.cols(); ++j) {
        const double depth = penetration(x(1, j));
        energy += 0.5 * model.k_ground * depth * depth;
    }
    return energy;
}

void add_ground_spring_forces(const Model& model, const Points& x, Points& force) {
    for (int j = 0; j < x.cols(); ++j) force(1, j) += model.k_ground * penetration(x(1, j));
}

ContactStep apply_ground_damping_and_friction(const Model& model, const Points& x, double dt,
                                              Points& v) {
    const double m = model.particle_mass_kg;
    const double damping_factor = 1.0 / (1.0 + dt * model.b_ground / m);
    ContactStep step;
    for (int j = 0; j < x.cols(); ++j) {
        const double height = x(1, j);
        const double vy = v(1, j);
        if (height + dt * vy >= 0 && height >= 0) continue;  // cannot touch within the step

        const double spring_impulse = dt * model.k_ground * penetration(height);
        // The damper alone would give vy * damping_factor; it may not pull harder than the
        // spring pushes, so the particle leaves at least as fast as the spring alone allows.
        const double vy_damped = std::max(vy * damping_factor, vy - spring_impulse / m);
        const double normal_impulse = spring_impulse + m * (vy_damped - vy);
        v(1, j) = vy_damped;
        if (normal_impulse <= 0) continue;
        step.normal_impulse_Ns += normal_impulse;
        ++step.contacts;

        const double vx = v(0, j);
        v(0, j) = m * std::abs(vx) <= model.constants.mu_static * normal_impulse
                      ? 0.0
                      : vx - std::copysign(model.constants.mu_kinetic * normal_impulse / m, vx);
    }
    return step;
}

}  // namespace ringjump
