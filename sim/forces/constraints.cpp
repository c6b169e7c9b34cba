#include <ringjump/sim/forces/constraints.hpp>

#include <cmath>
#include <limits>

#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

void EdgeConstraints::factorize(const Model& model, const Points& x) {
    const int n = static_cast<int>(x.cols());
    const Eigen::VectorXd& w = model.inverse_mass;
    reference_edges_.resize(2, n);
    for (int k = 0; k < n; ++k) reference_edges_.col(k) = edge(x, k);
    // grad g_k is -e_k on particle k and +e_k on particle k+1; rows k and k+1 share k+1. Every
    // entry of the band is written: A(k, k) and A(k, k + 1).
    if (solver_.size() != n) solver_.resize(n, 1);
    double* band = solver_.upper_band();
    for (int k = 0; k < n; ++k) {
        const int next = wrap(k + 1, n);
        band[2 * k] = reference_edges_.col(k).squaredNorm() * (w(k) + w(next));
        band[2 * k + 1] = -reference_edges_.col(k).dot(reference_edges_.col(next)) * w(next);
    }
    solver_.factorize();
}

bool EdgeConstraints::project_positions(const Model& model, Points& x_new,
                                        Eigen::VectorXd& lambda, double tolerance) {
    const int n = static_cast<int>(x_new.cols());
    const double l2 = model.edge_length_m * model.edge_length_m;
    const Eigen::VectorXd& w = model.inverse_mass;
    work_.resize(n);
    auto shift = [&](const Eigen::VectorXd& correction) {
        for (int k = 0; k < n; ++k) {
            const int next = wrap(k + 1, n);
            x_new.col(k) += w(k) * correction(k) * reference_edges_.col(k);
            x_new.col(next) -= w(next) * correction(k) * reference_edges_.col(k);
        }
    };
    // Start from the last step's multipliers (sign: x += -M^-1 G^T lambda): the tension changes
    // little from step to step, so this saves an iteration or two.
    if (lambda.size() == n) shift(-lambda);
    else lambda.setZero(n);
    // Quasi-Newton: the Jacobian G(x) M^-1 G(x_ref)^T is replaced by the factorised A(x_ref);
    // within one step x moves by far less than l, so each iteration gains several digits.
    // Far from the origin the edges themselves carry rounding error: an edge is the difference of
    // two coordinates of size |x|, so 1/2 |e|^2 is off by about sqrt(2) eps |x| l. No iteration
    // gets below that, so the tolerance never asks for less (3 eps |x| l: a margin of two). It
    // matters for a fine ring (small l) high in a long flight.
    const double rounding_floor =
        3 * std::numeric_limits<double>::epsilon() * x_new.cwiseAbs().maxCoeff() * model.edge_length_m;
    const double allowed = std::max(tolerance * l2, rounding_floor);
    for (int iteration = 0; iteration < 20; ++iteration) {
        double worst = 0;
        for (int k = 0; k < n; ++k) {
            work_(k) = 0.5 * (edge(x_new, k).squaredNorm() - l2);
            worst = std::max(worst, std::abs(work_(k)));
        }
        if (worst <= allowed) return true;
        if (!std::isfinite(worst) || worst > l2) return false;  // hopeless: far too large a step
        solver_.solve(work_);  // the correction to lambda
        shift(work_);
        lambda -= work_;
    }
    lambda.resize(0);  // no guess from a failed projection
    return false;
}

void EdgeConstraints::add_projection(const Model& model, const Eigen::VectorXd& lambda,
                                     double scale, Points& v) const {
    const int n = static_cast<int>(v.cols());
    // -scale / m, per particle when the masses differ (a uniform ring divides once, as it
    // always did: the same bits).
    const double factor = -scale / model.particle_mass_kg;
    auto factor_at = [&](int j) { return model.uniform ? factor : -scale * model.inverse_mass(j); };
    for (int k = 0; k < n; ++k) {
        const int next = wrap(k + 1, n);
        v.col(k) += factor_at(k) * lambda(k) * reference_edges_.col(k);
        v.col(next) -= factor_at(next) * lambda(k) * reference_edges_.col(k);
    }
}

void EdgeConstraints::project_velocities(const Model& model, Points& v) {
    const int n = static_cast<int>(v.cols());
    const Eigen::VectorXd& w = model.inverse_mass;
    work_.resize(n);
    for (int k = 0; k < n; ++k)
        work_(k) = reference_edges_.col(k).dot(v.col(wrap(k + 1, n)) - v.col(k));
    solver_.solve(work_);  // mu
    for (int k = 0; k < n; ++k) {
        const int next = wrap(k + 1, n);
        v.col(k) += w(k) * work_(k) * reference_edges_.col(k);
        v.col(next) -= w(next) * work_(k) * reference_edges_.col(k);
    }
}

double max_edge_strain(const Model& model, const Points& x) {
    double worst = 0;
    for (int k = 0; k < x.cols(); ++k)
        worst = std::max(worst, std::abs(edge(x, k).norm() / model.edge_length_m - 1.0));
    return worst;
}

}  // namespace ringjump
