#include <ringjump/sim/forces/bending.hpp>

#include <cmath>

namespace ringjump {

void BendingGeometry::compute(const Model& model, const Points& x) {
    const int n = static_cast<int>(x.cols());
    theta.resize(n);
    gradient.resize(n);
    // Each edge and the gradient of its direction once, shared by the two turnings it bounds
    // (the same arithmetic as turning_angle and turning_gradient, so the same bits).
    edges_.resize(2, n);
    edge_gradients_.resize(2, n);
    for (int k = 0; k < n; ++k) {
        edges_.col(k) = edge(x, k);
        edge_gradients_.col(k) = angle_gradient(edges_.col(k));
    }
    for (int j = 0; j < n; ++j) {
        const int previous = wrap(j - 1, n);
        const Eigen::Vector2d a = edges_.col(previous), b = edges_.col(j);
        theta(j) = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)) - model.rest_turning_rad;
        const Eigen::Vector2d ga = edge_gradients_.col(previous), gb = edge_gradients_.col(j);
        gradient[j] = {ga, -ga - gb, gb};
    }
}

double BendingGeometry::energy(const Model& model) const { return bending_energy_of_angles(model, theta); }

double bending_energy_of_angles(const Model& model, const Eigen::VectorXd& theta) {
    if (model.uniform) return 0.5 * model.k_bend * theta.squaredNorm();
    return 0.5 * model.joint_k_bend.dot(theta.cwiseAbs2());
}

void add_bending_forces(const Model& model, const BendingGeometry& geometry, Points& force) {
    const int n = static_cast<int>(geometry.theta.size());
    for (int j = 0; j < n; ++j) {
        const double torque = model.joint_k_bend(j) * geometry.theta(j);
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
    double sum = 0, weighted = 0;
    for (int j = 0; j < x.cols(); ++j) {
        const double theta = turning_angle(x, j) - model.rest_turning_rad;
        sum += theta * theta;
        if (!model.uniform) weighted += model.joint_k_bend(j) * theta * theta;
    }
    return model.uniform ? 0.5 * model.k_bend * sum : 0.5 * weighted;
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

}  // namespace ringjump
