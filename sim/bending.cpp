#include "bending.hpp"

namespace ringjump {

void BendingGeometry::compute(const Model& model, const Points& x) {
    const int n = static_cast<int>(x.cols());
    theta.resize(n);
    gradient.resize(n);
    for (int j = 0; j < n; ++j) {
        theta(j) = turning_angle(x, j) - model.rest_turning_rad;
        gradient[j] = turning_gradient(x, j);
    }
}

double BendingGeometry::energy(const Model& model) const {
    return 0.5 * model.k_bend * theta.squaredNorm();
}

void add_bending_forces(const Model& model, const BendingGeometry& geometry, Points& force) {
    const int n = static_cast<int>(geometry.theta.size());
    for (int j = 0; j < n; ++j) {
        const double torque = model.k_bend * geometry.theta(j);
        const TurningGradient& g = geometry.gradient[j];
        force.col(wrap(j - 1, n)) -= torque * g.previous;
        force.col(j) -= torque * g.self;
        force.col(wrap(j + 1, n)) -= torque * g.next;
    }
}

void bending_rates(const BendingGeometry& geometry, const Points& v, Eigen::VectorXd& rates) {
    const int n = static_cast<int>(geometry.theta.size());
    rates.resize(n);
    for (int j = 0; j < n; ++j) {
        const TurningGradient& g = geometry.gradient[j];
        rates(j) = g.previous.dot(v.col(wrap(j - 1, n))) + g.self.dot(v.col(j)) +
                   g.next.dot(v.col(wrap(j + 1, n)));
    }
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
    BendingGeometry geometry;
    geometry.compute(model, x);
    add_bending_forces(model, geometry, force);
}

Eigen::VectorXd bending_rates(const Points& x, const Points& v) {
    BendingGeometry geometry;
    geometry.gradient.resize(x.cols());
    geometry.theta.setZero(x.cols());  // the rates do not depend on the angles themselves
    for (int j = 0; j < x.cols(); ++j) geometry.gradient[j] = turning_gradient(x, j);
    Eigen::VectorXd rates;
    bending_rates(geometry, v, rates);
    return rates;
}

void BendingDamper::apply(const Model& model, const BendingGeometry& geometry, double dt,
                          Points& v) {
    if (model.b_bend == 0) return;
    const int n = static_cast<int>(geometry.theta.size());
    const std::vector<TurningGradient>& grad = geometry.gradient;

    // Row j of J touches particles j-1, j, j+1; rows j and j+1 share particles j and j+1,
    // rows j and j+2 share particle j+1.
    const double scale = dt * model.b_bend / model.particle_mass_kg;
    solver_.resize(n, 2);
    for (int j = 0; j < n; ++j) {
        const TurningGradient& a = grad[j];
        const TurningGradient& b = grad[wrap(j + 1, n)];
        const TurningGradient& c = grad[wrap(j + 2, n)];
        const double diagonal =
            a.previous.squaredNorm() + a.self.squaredNorm() + a.next.squaredNorm();
        solver_.set(j, j, 1.0 + scale * diagonal);
        solver_.set(j, wrap(j + 1, n), scale * (a.self.dot(b.previous) + a.next.dot(b.self)));
        solver_.set(j, wrap(j + 2, n), scale * a.next.dot(c.previous));
    }
    solver_.factorize();  // I + positive semidefinite: always positive definite

    bending_rates(geometry, v, impulse_);
    impulse_ *= dt * model.b_bend;  // mu = dt b theta_dot+, after the solve
    solver_.solve(impulse_);
    const double inverse_mass = 1.0 / model.particle_mass_kg;
    for (int j = 0; j < n; ++j) {
        const double dv = inverse_mass * impulse_(j);
        v.col(wrap(j - 1, n)) -= dv * grad[j].previous;
        v.col(j) -= dv * grad[j].self;
        v.col(wrap(j + 1, n)) -= dv * grad[j].next;
    }
}

}  // namespace ringjump
