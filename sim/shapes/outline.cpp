#include <ringjump/sim/shapes/outline.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

double metres_per_unit(const std::string& units, const std::string& where) {
    if (units == "m") return 1.0;
    if (units == "mm") return 1e-3;
    throw InputError(where + ": unknown unit '" + units + "' (m or mm)");
}

namespace {

std::string mm(double metres) {
    std::ostringstream out;
    out << std::setprecision(6) << metres * 1e3 << " mm";
    return out.str();
}

// Arc length at each vertex of the closed polygon, and the whole perimeter last (n + 1 values).
std::vector<double> arc_lengths(const Points& x) {
    const int n = static_cast<int>(x.cols());
    std::vector<double> arc(static_cast<std::size_t>(n) + 1, 0.0);
    for (int j = 0; j < n; ++j) arc[j + 1] = arc[j] + edge(x, j).norm();
    return arc;
}

// Nearest distances from points to a closed polygon's edges: the edges binned in a uniform grid
// of about one edge per cell over a given box, the cells searched in square rings around the
// point until no unseen edge can be nearer than the best found.
class NearestEdge {
public:
    NearestEdge(const Points& polygon, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi)
        : x_(polygon), lo_(lo) {
        const int n = static_cast<int>(x_.cols());
        const Eigen::Vector2d extent = (hi - lo).cwiseMax(0.0);
        const double mean_edge = perimeter(x_) / n;
        cell_ = std::max({std::sqrt(extent.x() * extent.y() / n), mean_edge,
                          1e-7 * extent.maxCoeff(), 1e-300});
        auto boxes = [&](int j) {
            const Eigen::Vector2d a = x_.col(j), b = x_.col(wrap(j + 1, n));
            const auto [lx, ly] = cell_of(a.cwiseMin(b));
            const auto [hx, hy] = cell_of(a.cwiseMax(b));
            return std::array<long long, 4>{lx, hx, ly, hy};
        };
        // Coarser while long edges' boxes would fill more than 8 n cells (the work stays O(n)).
        for (;;) {
            nx_ = static_cast<long long>(extent.x() / cell_) + 1;
            ny_ = static_cast<long long>(extent.y() / cell_) + 1;
            double entries = 0;
            for (int j = 0; j < n; ++j) {
                const auto [lx, hx, ly, hy] = boxes(j);
                entries += static_cast<double>((hx - lx + 1) * (hy - ly + 1));
            }
            if (entries <= 8.0 * n + 64) break;
            cell_ *= 2;
        }
        start_.assign(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
        auto for_cells = [&](int j, auto&& visit) {
            const auto [lx, hx, ly, hy] = boxes(j);
            for (long long cx = lx; cx <= hx; ++cx)
                for (long long cy = ly; cy <= hy; ++cy) visit(cx * ny_ + cy);
        };
        for (int j = 0; j < n; ++j) for_cells(j, [&](long long c) { ++start_[c + 1]; });
        for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
        edges_.resize(start_.back());
        std::vector<long long> fill(start_.begin(), start_.end() - 1);
        for (int j = 0; j < n; ++j) for_cells(j, [&](long long c) { edges_[fill[c]++] = j; });
    }

    double distance(const Eigen::Vector2d& p) const {
        const int n = static_cast<int>(x_.cols());
        const auto [px, py] = cell_of(p);
        double best = std::numeric_limits<double>::infinity();
        const long long rings = std::max(nx_, ny_);
        for (long long r = 0; r <= rings; ++r) {
            for (long long cx = px - r; cx <= px + r; ++cx) {
                if (cx < 0 || cx >= nx_) continue;
                const bool edge_column = cx == px - r || cx == px + r;
                for (long long cy = py - r; cy <= py + r; cy += edge_column ? 1 : 2 * r) {
                    if (cy >= 0 && cy < ny_) {
                        const long long c = cx * ny_ + cy;
                        for (long long k = start_[c]; k < start_[c + 1]; ++k) {
                            const int j = edges_[k];
                            best = std::min(best, point_segment_distance(p, x_.col(j), x_.col(wrap(j + 1, n))));
                        }
                    }
                    if (r == 0) break;
                }
            }
            // Every edge not yet seen lies outside the block of rings 0..r, at least r cells away.
            if (best <= static_cast<double>(r) * cell_) break;
        }
        return best;
    }

private:
    std::pair<long long, long long> cell_of(const Eigen::Vector2d& p) const {
        auto index = [&](double v, long long count) {
            return std::clamp(static_cast<long long>(std::floor(v / cell_)), 0LL, count - 1);
        };
        return {index(p.x() - lo_.x(), nx_), index(p.y() - lo_.y(), ny_)};
    }

    const Points& x_;
    Eigen::Vector2d lo_;
    double cell_ = 1;
    long long nx_ = 1, ny_ = 1;
    std::vector<long long> start_;  // edges of cell c: edges_[start_[c] .. start_[c + 1])
    std::vector<int> edges_;
};

// Points along the closed polygon no further apart than `spacing`: every vertex, and each edge
// longer than that cut into an even number of equal parts (so its midpoint is among them).
std::vector<Eigen::Vector2d> samples_along(const Points& x, double spacing) {
    const int n = static_cast<int>(x.cols());
    std::vector<Eigen::Vector2d> out;
    out.reserve(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d a = x.col(j), e = edge(x, j);
        const long long parts =
            e.norm() <= spacing ? 1 : 2 * static_cast<long long>(std::ceil(e.norm() / (2 * spacing)));
        for (long long k = 0; k < parts; ++k) out.push_back(a + e * (static_cast<double>(k) / parts));
    }
    return out;
}

}  // namespace

Outline clean_outline(const Points& raw, double metres_per_unit, const std::string& source) {
    Outline outline;
    outline.points_read = static_cast<int>(raw.cols());
    for (Eigen::Index j = 0; j < raw.cols(); ++j)
        if (!std::isfinite(raw(0, j)) || !std::isfinite(raw(1, j)))
            throw InputError(source + ": point " + std::to_string(j) +
                             " has a coordinate that is not a finite number");
    if (raw.cols() < kMinOutlinePoints)
        throw InputError(source + ": " + std::to_string(raw.cols()) + " points; an outline needs at least " +
                         std::to_string(kMinOutlinePoints));
    const Points x = raw * metres_per_unit;
    const double size = (x.rowwise().maxCoeff() - x.rowwise().minCoeff()).maxCoeff();
    const double repeat = 1e-12 * size;  // a point this near the one before it is the same point
    std::vector<Eigen::Index> kept;
    kept.reserve(static_cast<std::size_t>(x.cols()));
    for (Eigen::Index j = 0; j < x.cols(); ++j)
        if (kept.empty() || (x.col(j) - x.col(kept.back())).norm() > repeat) kept.push_back(j);
    while (kept.size() > 1 && (x.col(kept.back()) - x.col(kept.front())).norm() <= repeat) kept.pop_back();
    outline.points_dropped = static_cast<int>(x.cols()) - static_cast<int>(kept.size());
    if (kept.size() < static_cast<std::size_t>(kMinOutlinePoints))
        throw InputError(source + ": " + std::to_string(kept.size()) + " distinct points (of " +
                         std::to_string(raw.cols()) + "); an outline needs at least " +
                         std::to_string(kMinOutlinePoints));
    const int n = static_cast<int>(kept.size());
    Points points(2, n);
    for (int j = 0; j < n; ++j) points.col(j) = x.col(kept[static_cast<std::size_t>(j)]);

    // Closed: the step from the last point back to the first is no longer than twice the
    // longest of the others (uneven spacing allowed); a longer one is a trace that stopped short.
    double longest = 0;
    for (int j = 0; j + 1 < n; ++j) longest = std::max(longest, edge(points, j).norm());
    const double gap = edge(points, n - 1).norm();
    if (gap > 2 * longest)
        throw InputError(source + ": not a closed outline: the last point is " + mm(gap) +
                         " from the first, more than twice the longest step between the others (" +
                         mm(longest) + "); a trace must come back to its start (the last point may "
                         "repeat the first)");
    if (const auto crossing = find_self_crossing(points)) {
        const auto [i, j] = *crossing;
        std::ostringstream out;
        out << source << ": the outline crosses itself: the step from point " << i << " to " << i + 1
            << " meets the step from point " << j << " to " << wrap(j + 1, n) << " (near x = "
            << points(0, j) / metres_per_unit << ", y = " << points(1, j) / metres_per_unit
            << "; points counted from 0 after repeats are dropped)";
        throw InputError(out.str());
    }
    const double area = signed_area(points);
    if (!(std::abs(area) > 0)) throw InputError(source + ": the outline encloses no area");
    if (area < 0) {  // clockwise: the same points the other way round, the first kept first
        const Points given = points;
        for (int j = 1; j < n; ++j) points.col(j) = given.col(n - j);
        outline.turned_round = true;
    }
    outline.points = std::move(points);
    return outline;
}

Points resample_at_equal_arc(const Points& outline, int n) {
    const int m = static_cast<int>(outline.cols());
    const std::vector<double> arc = arc_lengths(outline);
    const double length = arc.back();
    Points out(2, n);
    int k = 0;  // the edge holding the current target
    for (int j = 0; j < n; ++j) {
        const double target = length * j / n;
        while (k + 1 < m && arc[k + 1] <= target) ++k;
        const double along = arc[k + 1] > arc[k] ? (target - arc[k]) / (arc[k + 1] - arc[k]) : 0.0;
        out.col(j) = outline.col(k) + along * edge(outline, k);
    }
    return out;
}

Points smooth_outline(const Points& outline, double width_m, const std::string& source) {
    const double length = perimeter(outline);
    if (!std::isfinite(length)) throw InputError(source + ": the outline's perimeter is not a finite number");
    if (!(width_m > 0 && std::isfinite(width_m) && width_m <= length / 8)) {
        std::ostringstream out;
        out << source << ": smoothing width " << width_m << " m must be positive and at most an "
            << "eighth of the outline's perimeter (" << length / 8 << " m)";
        throw InputError(out.str());
    }
    const int m = static_cast<int>(std::clamp(std::ceil(4 * length / width_m), 64.0, 2097152.0));
    const Points even = resample_at_equal_arc(outline, m);
    const double step = length / m;
    const int reach = std::min(static_cast<int>(std::ceil(5 * width_m / step)), (m - 1) / 2);
    std::vector<double> weights(static_cast<std::size_t>(reach) + 1);
    double total = 0;
    for (int k = 0; k <= reach; ++k) {
        weights[k] = std::exp(-0.5 * std::pow(k * step / width_m, 2));
        total += k == 0 ? weights[k] : 2 * weights[k];
    }
    Points smooth = Points::Zero(2, m);
    for (int j = 0; j < m; ++j) {
        Eigen::Vector2d sum = weights[0] * even.col(j);
        for (int k = 1; k <= reach; ++k)
            sum += weights[k] * (even.col(wrap(j + k, m)) + even.col(wrap(j - k, m)));
        smooth.col(j) = sum / total;
    }
    return smooth;
}

double largest_distance(const Points& a, const Points& b) {
    const Eigen::Vector2d lo = a.rowwise().minCoeff().cwiseMin(b.rowwise().minCoeff());
    const Eigen::Vector2d hi = a.rowwise().maxCoeff().cwiseMax(b.rowwise().maxCoeff());
    const double spacing = std::max(perimeter(a) / a.cols(), perimeter(b) / b.cols()) / 32;
    double largest = 0;
    const NearestEdge near_a(a, lo, hi), near_b(b, lo, hi);
    for (const Eigen::Vector2d& p : samples_along(a, spacing)) largest = std::max(largest, near_b.distance(p));
    for (const Eigen::Vector2d& p : samples_along(b, spacing)) largest = std::max(largest, near_a.distance(p));
    return largest;
}

TracedRing ring_from_outline(const Model& model, const Outline& outline,
                             std::optional<double> smooth_m, const std::string& source,
                             std::optional<double> self_gap_m) {
    TracedRing ring;
    ResampleReport& report = ring.report;
    report.points_in = outline.points_read;
    report.points_used = static_cast<int>(outline.points.cols());
    report.particles = model.particles;
    report.turned_round = outline.turned_round;
    const Points shape = smooth_m ? smooth_outline(outline.points, *smooth_m, source) : outline.points;
    report.smooth_m = smooth_m.value_or(0.0);
    report.perimeter_m = perimeter(shape);

    const double ratio = report.perimeter_m / model.circumference_m;
    if (!(std::abs(ratio - 1) <= kPerimeterTolerance)) {  // NaN too (an outline of 1e300 m)
        std::ostringstream out;
        out << source << ": the outline's perimeter is " << mm(report.perimeter_m)
            << ", the ring's circumference pi d is " << mm(model.circumference_m) << " (d = "
            << mm(model.constants.diameter_m) << "): " << ratio << " times it, more than "
            << kPerimeterTolerance * 100 << " % apart. It is the outline of a ring of diameter "
            << std::setprecision(6) << report.perimeter_m / kPi << " m (--diameter "
            << report.perimeter_m / kPi << ")";
        if (ratio > 100 && ratio < 1e4) out << ", or its coordinates are millimetres (--units mm)";
        if (ratio > 1e-4 && ratio < 1e-2) out << ", or its coordinates are metres (--units m)";
        if (smooth_m) out << "; smoothing shortens a noisy trace, and a wider smoothing shortens it more";
        else if (ratio > 1 && ratio < 1.5) out << "; a noisy trace is longer than its curve (--smooth)";
        throw InputError(out.str());
    }
    report.scale = 1 / ratio;
    const Eigen::Vector2d centre = shape.rowwise().mean();
    const Points scaled = ((shape.colwise() - centre) * report.scale).colwise() + centre;
    const Points given = ((outline.points.colwise() - centre) * report.scale).colwise() + centre;

    Points x = project_onto_edge_lengths(model, resample_at_equal_arc(scaled, model.particles), source);
    require_clear_of_itself(x, self_gap_m.value_or(self_gap_of_strip(model.constants.strip_thickness_m)),
                            source + " (resampled to " + std::to_string(model.particles) + " particles)");
    report.max_distance_m = largest_distance(x, given);
    place_on_ground(x);
    report.stored_energy_J = bending_energy(model, x);

    std::ostringstream scaled_note;
    scaled_note << "perimeter " << mm(report.perimeter_m) << " scaled by " << std::setprecision(6)
                << report.scale << " to the circumference " << mm(model.circumference_m);
    if (report.turned_round) report.notes.push_back("the outline ran clockwise: turned round");
    if (std::abs(report.scale - 1) > 1e-6) report.notes.push_back(scaled_note.str());  // else rounding
    ring.position = std::move(x);
    return ring;
}

}  // namespace ringjump
