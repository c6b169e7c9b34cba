#include "constraints.hpp"

#include <cmath>

#include "geometry.hpp"

namespace ringjump {

void EdgeConstraints::factorize(const Model& model, const Points& x) {
    const int n = static_cast<int>(x.cols());
    const double inverse_mass = 1.0 / model.particle_mass_kg;
    reference_ = x;
    // grad g_k is -e_k on particle k and +e_k on particle k+1; rows k and k+1 share k+1.
    entries_.clear();
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d e = edge(x, k);
        const Eigen::Vector2d next = edge(x, wrap(k + 1, n));
        entries_.emplace_back(k, k, 2.0 * e.squaredNorm() * inverse_mass);
        const double off = -e.dot(next) * inverse_mass;
        entries_.emplace_back(k, wrap(k + 1, n), off);
        entries_.emplace_back(wrap(k + 1, n), k, off);
    }
    system_.resize(n, n);
    system_.setFromTriplets(entries_.begin(), entries_.end());
    if (!analysed_) {
        solver_.analyzePattern(system_);
        analysed_ = true;
    }
    solver_.factorize(system_);
}

bool EdgeConstraints::project_positions(const Model& model, Points& x_new, double tolerance) {
    const int n = static_cast<int>(x_new.cols());
    const double l2 = model.edge_length_m * model.edge_length_m;
    const double inverse_mass = 1.0 / model.particle_mass_kg;
    Eigen::VectorXd violation(n);
    // Quasi-Newton: the Jacobian G(x) M^-1 G(x_ref)^T is replaced by the factorised A(x_ref);
    // within one step x moves by far less than l, so each iteration gains several digits.
    for (int iteration = 0; iteration < 12; ++iteration) {
        double worst = 0;
        for (int k = 0; k < n; ++k) {
            violation(k) = 0.5 * (edge(x_new, k).squaredNorm() - l2);
            worst = std::max(worst, std::abs(violation(k)));
        }
        if (worst <= tolerance * l2) return true;
        const Eigen::VectorXd lambda = solver_.solve(violation);
        for (int k = 0; k < n; ++k) {
            const Eigen::Vector2d e = edge(reference_, k);
            x_new.col(k) += inverse_mass * lambda(k) * e;
            x_new.col(wrap(k + 1, n)) -= inverse_mass * lambda(k) * e;
        }
        if (!x_new.allFinite()) return false;
    }
    return false;
}

void EdgeConstraints::project_velocities(const Model& model, Points& v) {
    const int n = static_cast<int>(v.cols());
    const double inverse_mass = 1.0 / model.particle_mass_kg;
    Eigen::VectorXd rate(n);
    for (int k = 0; k < n; ++k)
        rate(k) = edge(reference_, k).dot(v.col(wrap(k + 1, n)) - v.col(k));
    const Eigen::VectorXd mu = solver_.solve(rate);
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d e = edge(reference_, k);
        v.col(k) += inverse_mass * mu(k) * e;
        v.col(wrap(k + 1, n)) -= inverse_mass * mu(k) * e;
    }
}

double max_edge_strain(const Model& model, const Points& x) {
    double worst = 0;
    for (int k = 0; k < x.cols(); ++k)
        worst = std::max(worst, std::abs(edge(x, k).norm() / model.edge_length_m - 1.0));
    return worst;
}

}  // namespace ringjump
