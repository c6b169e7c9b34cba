#include "shapes.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "constraints.hpp"
#include "errors.hpp"
#include "geometry.hpp"

namespace ringjump {

Points ring_from_bending_angles(const Model& model, const Eigen::VectorXd& theta) {
    const int n = model.particles;
    Points x(2, n);
    // Edge j leaves particle j at direction psi_j; psi_0 = half the turning at particle 0.
    double direction = 0.5 * (model.rest_turning_rad + theta(0));
    x.col(0).setZero();
    for (int j = 1; j < n; ++j) {
        x.col(j) = x.col(j - 1) +
                   model.edge_length_m * Eigen::Vector2d(std::cos(direction), std::sin(direction));
        direction += model.rest_turning_rad + theta(j);
    }
    return x;
}

void place_on_ground(Points& x) {
    const double lowest = x.row(1).minCoeff();
    const double centre = x.row(0).mean();
    x.row(1).array() -= lowest;
    x.row(0).array() -= centre;
}

namespace {

void require_clear_of_itself(const Points& x, double self_gap_m, const std::string& what) {
    const double nearest = min_self_distance(x);
    if (nearest < self_gap_m) {
        std::ostringstream out;
        out << what << " comes within " << nearest * 1e3 << " mm of itself (needs at least "
            << self_gap_m * 1e3 << " mm: the strip's thickness plus a margin)";
        throw InputError(out.str());
    }
}

}  // namespace

Points oval_shape(const Model& model, double stored_energy_J, double self_gap_m) {
    if (!(stored_energy_J >= 0) || !std::isfinite(stored_energy_J))
        throw InputError("stored energy " + std::to_string(stored_energy_J) +
                         " J must be finite and non-negative");
    const int n = model.particles;
    if (n % 2 != 0)
        throw InputError("the oval needs an even particle count (got " + std::to_string(n) +
                         ") to close by symmetry");
    const double amplitude = std::sqrt(4.0 * stored_energy_J / (model.k_bend * n));
    Eigen::VectorXd theta(n);
    for (int j = 0; j < n; ++j) theta(j) = -amplitude * std::cos(4.0 * kPi * j / n);
    Points x = ring_from_bending_angles(model, theta);
    std::ostringstream what;
    what << "the oval at " << stored_energy_J << " J";
    require_clear_of_itself(x, self_gap_m, what.str());
    place_on_ground(x);
    return x;
}

Points read_shape_csv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InputError("cannot open shape file '" + path + "'");
    std::string line;
    if (!std::getline(in, line)) throw InputError(path + ": empty file, expected a header 'x,y'");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line != "x,y")
        throw InputError(path + ":1: expected the header 'x,y', found '" + line + "'");
    std::vector<Eigen::Vector2d> points;
    int number = 1;
    while (std::getline(in, line)) {
        ++number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        std::istringstream fields(line);
        std::string xs, ys, extra;
        if (!std::getline(fields, xs, ',') || !std::getline(fields, ys, ',') ||
            std::getline(fields, extra, ','))
            throw InputError(path + ":" + std::to_string(number) +
                             ": expected two numbers 'x,y', found '" + line + "'");
        try {
            std::size_t used_x = 0, used_y = 0;
            const double xv = std::stod(xs, &used_x), yv = std::stod(ys, &used_y);
            if (used_x != xs.size() || used_y != ys.size() || !std::isfinite(xv) ||
                !std::isfinite(yv))
                throw std::invalid_argument("not finite");
            points.emplace_back(xv, yv);
        } catch (const std::exception&) {
            throw InputError(path + ":" + std::to_string(number) + ": '" + line +
                             "' is not a pair of finite numbers");
        }
    }
    if (points.size() < 8)
        throw InputError(path + ": " + std::to_string(points.size()) +
                         " particles; a ring needs at least 8");
    Points x(2, static_cast<Eigen::Index>(points.size()));
    for (std::size_t j = 0; j < points.size(); ++j) x.col(static_cast<Eigen::Index>(j)) = points[j];
    return x;
}

Points prepare_traced_shape(const Model& model, const Points& raw, const std::string& source,
                            double edge_tolerance, double self_gap_m) {
    if (raw.cols() != model.particles)
        throw InputError(source + ": has " + std::to_string(raw.cols()) +
                         " particles, the model " + std::to_string(model.particles));
    for (int k = 0; k < raw.cols(); ++k) {
        const double ratio = edge(raw, k).norm() / model.edge_length_m;
        if (std::abs(ratio - 1.0) > edge_tolerance) {
            std::ostringstream out;
            out << source << ": edge " << k << " (particles " << k << " to "
                << wrap(k + 1, model.particles) << ") is " << edge(raw, k).norm() * 1e3
                << " mm; every edge must be l = " << model.edge_length_m * 1e3
                << " mm (circumference pi d / N) within " << edge_tolerance * 100 << " %";
            throw InputError(out.str());
        }
    }
    if (signed_area(raw) <= 0)
        throw InputError(source + ": the particles run clockwise; list them counterclockwise");
    require_clear_of_itself(raw, self_gap_m, source);

    // Least-distance projection onto exact edge lengths: SHAKE from the raw points.
    Points x = raw;
    EdgeConstraints constraints;
    constraints.factorize(model, raw);
    if (!constraints.project_positions(model, x, 1e-14))
        throw InputError(source + ": cannot be brought to equal edge lengths");
    place_on_ground(x);
    return x;
}

void write_shape_csv(const std::string& path, const Points& x) {
    std::ofstream out(path);
    if (!out) throw InputError("cannot write '" + path + "'");
    out << "x,y\n" << std::setprecision(17);
    for (int j = 0; j < x.cols(); ++j) out << x(0, j) << ',' << x(1, j) << '\n';
}

}  // namespace ringjump
