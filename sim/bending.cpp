#include "bending.hpp"

#include "geometry.hpp"

namespace ringjump {

Eigen::VectorXd bending_angles(const Model& model, const Points& x) {
    return turning_angles(x).array() - model.rest_turning_rad;
}

double bending_energy(const Model& model, const Points& x) {
    double sum = 0;
    for (int j = 0; j < x.cols(); ++j) {
        const double theta = turning_angle(x, j) - model.rest_turning_rad;
        sum += theta * theta;
    }
    return 0.5 * model.k_bend * sum;
}

void add_bending_forces(const Model& model, const Points& x, Points& force) {
    const int n = static_cast<int>(x.cols());
    for (int j = 0; j < n; ++j) {
        const double torque = model.k_bend * (turning_angle(x, j) - model.rest_turning_rad);
        const TurningGradient g = turning_gradient(x, j);
        force.col(wrap(j - 1, n)) -= torque * g.previous;
        force.col(j) -= torque * g.self;
        force.col(wrap(j + 1, n)) -= torque * g.next;
    }
}

Eigen::VectorXd bending_rates(const Points& x, const Points& v) {
    const int n = static_cast<int>(x.cols());
    Eigen::VectorXd rates(n);
    for (int j = 0; j < n; ++j) {
        const TurningGradient g = turning_gradient(x, j);
        rates(j) = g.previous.dot(v.col(wrap(j - 1, n))) + g.self.dot(v.col(j)) +
                   g.next.dot(v.col(wrap(j + 1, n)));
    }
    return rates;
}

void BendingDamper::apply(const Model& model, const Points& x, double dt, Points& v) {
    if (model.b_bend == 0) return;
    const int n = static_cast<int>(x.cols());
    std::vector<TurningGradient> grad(n);
    for (int j = 0; j < n; ++j) grad[j] = turning_gradient(x, j);

    // Row j of J touches particles j-1, j, j+1; rows j and j+1 share particles j and j+1,
    // rows j and j+2 share particle j+1.
    const double scale = dt * model.b_bend / model.particle_mass_kg;
    entries_.clear();
    for (int j = 0; j < n; ++j) {
        const TurningGradient& a = grad[j];
        const TurningGradient& b = grad[wrap(j + 1, n)];
        const TurningGradient& c = grad[wrap(j + 2, n)];
        const double diagonal =
            a.previous.squaredNorm() + a.self.squaredNorm() + a.next.squaredNorm();
        const double first = a.self.dot(b.previous) + a.next.dot(b.self);
        const double second = a.next.dot(c.previous);
        entries_.emplace_back(j, j, 1.0 + scale * diagonal);
        for (auto [k, value] : {std::pair{wrap(j + 1, n), first}, std::pair{wrap(j + 2, n), second}}) {
            entries_.emplace_back(j, k, scale * value);
            entries_.emplace_back(k, j, scale * value);
        }
    }
    system_.resize(n, n);
    system_.setFromTriplets(entries_.begin(), entries_.end());
    if (!analysed_) {
        solver_.analyzePattern(system_);
        analysed_ = true;
    }
    solver_.factorize(system_);

    const Eigen::VectorXd impulse =  // mu = dt b theta_dot+, the damper's angular impulse
        solver_.solve(dt * model.b_bend * bending_rates(x, v));
    const double inverse_mass = 1.0 / model.particle_mass_kg;
    for (int j = 0; j < n; ++j) {
        v.col(wrap(j - 1, n)) -= inverse_mass * impulse(j) * grad[j].previous;
        v.col(j) -= inverse_mass * impulse(j) * grad[j].self;
        v.col(wrap(j + 1, n)) -= inverse_mass * impulse(j) * grad[j].next;
    }
}

}  // namespace ringjump
