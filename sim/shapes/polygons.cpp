// Rings as polygons (polygons.hpp): from bending angles, placed on the ground, traced shapes
// checked and brought onto exact edges, the convex hull.
#include <ringjump/sim/shapes/polygons.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/model/limits.hpp>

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

void require_clear_of_itself(const Points& x, double self_gap_m, const std::string& what) {
    const double nearest = min_self_distance(x, self_neighbour_arc(self_gap_m));
    if (nearest < self_gap_m) {
        std::ostringstream out;
        out << what << " comes within " << nearest * 1e3 << " mm of itself (needs at least "
            << self_gap_m * 1e3 << " mm: the strip's thickness plus a margin)";
        throw InputError(out.str());
    }
}

Points project_onto_edge_lengths(const Model& model, const Points& raw, const std::string& source) {
    // Least-distance projection onto exact edge lengths: SHAKE from the raw points.
    Points x = raw;
    EdgeConstraints constraints;
    constraints.factorize(model, raw);
    Eigen::VectorXd multipliers;
    if (!constraints.project_positions(model, x, multipliers, 1e-14))
        throw InputError(source + ": cannot be brought to equal edge lengths");
    return x;
}

Points prepare_traced_shape(const Model& model, const Points& raw, const std::string& source,
                            double edge_tolerance, std::optional<double> self_gap_m) {
    if (raw.cols() != model.particles)
        throw InputError(source + ": has " + std::to_string(raw.cols()) +
                         " particles, the model " + std::to_string(model.particles));
    // A perimeter about 1000 times the circumference is an outline in millimetres.
    const double size_ratio = perimeter(raw) / model.circumference_m;
    if (size_ratio > 100 && size_ratio < 1e4) {
        std::ostringstream out;
        out << source << ": its perimeter is " << perimeter(raw) << " m, " << size_ratio
            << " times the ring's circumference pi d = " << model.circumference_m * 1e3
            << " mm: are the coordinates in millimetres? (--units mm)";
        throw InputError(out.str());
    }
    for (int k = 0; k < raw.cols(); ++k) {
        const double ratio = edge(raw, k).norm() / model.edge_length_m;
        if (std::abs(ratio - 1.0) > edge_tolerance) {
            std::ostringstream out;
            out << source << ": edge " << k << " (particles " << k << " to "
                << wrap(k + 1, model.particles) << ") is " << edge(raw, k).norm() * 1e3
                << " mm; every edge must be l = " << model.edge_length_m * 1e3
                << " mm (circumference pi d / N) within " << edge_tolerance * 100
                << " % (an outline of any spacing: --resample)";
            throw InputError(out.str());
        }
    }
    if (signed_area(raw) <= 0)
        throw InputError(source + ": the particles run clockwise; list them counterclockwise "
                                  "(or --resample, which turns an outline round)");
    require_clear_of_itself(raw, self_gap_m.value_or(self_gap_of_strip(model.constants.strip_thickness_m)),
                            source);
    Points x = project_onto_edge_lengths(model, raw, source);
    place_on_ground(x);
    return x;
}

// Andrew's monotone chain: indices of the convex hull, counterclockwise.
std::vector<int> convex_hull_indices(const Points& x) {
    std::vector<int> order(x.cols());
    for (int j = 0; j < x.cols(); ++j) order[j] = j;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        return x(0, a) < x(0, b) || (x(0, a) == x(0, b) && x(1, a) < x(1, b));
    });
    auto turn = [&](int o, int a, int b) {
        return (x(0, a) - x(0, o)) * (x(1, b) - x(1, o)) - (x(1, a) - x(1, o)) * (x(0, b) - x(0, o));
    };
    std::vector<int> hull(2 * order.size());
    int k = 0;
    for (int i : order) {
        while (k >= 2 && turn(hull[k - 2], hull[k - 1], i) <= 0) --k;
        hull[k++] = i;
    }
    for (int t = static_cast<int>(order.size()) - 2, lower = k + 1; t >= 0; --t) {
        const int i = order[t];
        while (k >= lower && turn(hull[k - 2], hull[k - 1], i) <= 0) --k;
        hull[k++] = i;
    }
    hull.resize(k - 1);
    return hull;
}

}  // namespace ringjump
