#include <ringjump/sim/model/geometry.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

namespace ringjump {

double turning_angle(const Points& x, int j) {
    const int n = static_cast<int>(x.cols());
    const Eigen::Vector2d a = edge(x, wrap(j - 1, n));
    const Eigen::Vector2d b = edge(x, j);
    const double cross = a.x() * b.y() - a.y() * b.x();
    return std::atan2(cross, a.dot(b));
}

Eigen::VectorXd turning_angles(const Points& x) {
    const int n = static_cast<int>(x.cols());
    Eigen::VectorXd angles(n);
    for (int j = 0; j < n; ++j) angles(j) = turning_angle(x, j);
    return angles;
}

TurningGradient turning_gradient(const Points& x, int j) {
    // angle(j) = direction(edge j) - direction(edge j-1); the direction of e = x_to - x_from
    // has gradient angle_gradient(e) at x_to and its negative at x_from.
    const int n = static_cast<int>(x.cols());
    const Eigen::Vector2d ga = angle_gradient(edge(x, wrap(j - 1, n)));
    const Eigen::Vector2d gb = angle_gradient(edge(x, j));
    return {ga, -ga - gb, gb};
}

Eigen::Vector2d centre_of_gravity(const Points& x, const Eigen::VectorXd* masses) {
    if (!masses) return x.rowwise().mean();
    return x * *masses / masses->sum();
}

double spin_rate(const Points& x, const Points& v, const Eigen::VectorXd* masses) {
    const Eigen::Vector2d centre = centre_of_gravity(x, masses), drift = centre_of_gravity(v, masses);
    double momentum = 0, inertia = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
        const Eigen::Vector2d r = x.col(j) - centre, u = v.col(j) - drift;
        const double m = masses ? (*masses)(j) : 1.0;
        momentum += m * (r.x() * u.y() - r.y() * u.x());
        inertia += m * r.squaredNorm();
    }
    return inertia > 0 ? momentum / inertia : 0.0;
}

double signed_area(const Points& x) {
    const int n = static_cast<int>(x.cols());
    double twice_area = 0;
    for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d p = x.col(j), q = x.col(wrap(j + 1, n));
        twice_area += p.x() * q.y() - q.x() * p.y();
    }
    return 0.5 * twice_area;
}

double perimeter(const Points& x) {
    double length = 0;
    for (int j = 0; j < x.cols(); ++j) length += edge(x, j).norm();
    return length;
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double length2 = ab.squaredNorm();
    const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    return (a + t * ab - p).norm();
}

namespace {

double cross2(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return u.x() * v.y() - u.y() * v.x();
}

double segment_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
    const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
    const double d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
    if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return 0.0;  // proper crossing
    return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                     point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}

}  // namespace

double min_self_distance(const Points& x) {
    const int n = static_cast<int>(x.cols());
    double nearest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
        // Edges i and j with |i - j| <= 2 (cyclically) share a particle or sit one edge apart;
        // on a smooth ring they are always close, so they say nothing about self-contact.
        for (int j = i + 3; j < n; ++j) {
            if (n - (j - i) < 3) continue;
            nearest = std::min(nearest, segment_distance(x.col(i), x.col(wrap(i + 1, n)),
                                                         x.col(j), x.col(wrap(j + 1, n))));
        }
    }
    return nearest;
}

std::optional<std::pair<int, int>> find_self_crossing(const Points& x) {
    const int n = static_cast<int>(x.cols());
    if (n < 4) return std::nullopt;
    std::vector<double> lengths(n);
    for (int j = 0; j < n; ++j) lengths[j] = edge(x, j).norm();
    std::vector<double> sorted = lengths;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    const double x0 = x.row(0).minCoeff(), y0 = x.row(1).minCoeff();
    const double extent = std::max(x.row(0).maxCoeff() - x0, x.row(1).maxCoeff() - y0);
    if (!std::isfinite(extent)) return std::nullopt;
    // Cells of two median edges (a typical edge spans one or two); coarser while the long edges'
    // boxes would fill more than 8 n cells. At most about 1e6 cells a side, so keys fit.
    double cell = std::max({2 * sorted[n / 2], extent * 1e-6, 1e-300});
    auto cells_of = [&](int j, double size) {
        const Eigen::Vector2d a = x.col(j), b = x.col(wrap(j + 1, n));
        const auto lo_x = static_cast<long long>((std::min(a.x(), b.x()) - x0) / size);
        const auto hi_x = static_cast<long long>((std::max(a.x(), b.x()) - x0) / size);
        const auto lo_y = static_cast<long long>((std::min(a.y(), b.y()) - y0) / size);
        const auto hi_y = static_cast<long long>((std::max(a.y(), b.y()) - y0) / size);
        return std::array<long long, 4>{lo_x, hi_x, lo_y, hi_y};
    };
    for (;;) {
        double count = 0;
        for (int j = 0; j < n; ++j) {
            const auto [lx, hx, ly, hy] = cells_of(j, cell);
            count += static_cast<double>((hx - lx + 1) * (hy - ly + 1));
        }
        if (count <= 8.0 * n) break;
        cell *= 2;
    }
    const long long side = static_cast<long long>(extent / cell) + 2;
    std::vector<std::pair<long long, int>> entries;  // (cell key, edge)
    entries.reserve(static_cast<std::size_t>(2 * n));
    for (int j = 0; j < n; ++j) {
        const auto [lx, hx, ly, hy] = cells_of(j, cell);
        for (long long cx = lx; cx <= hx; ++cx)
            for (long long cy = ly; cy <= hy; ++cy) entries.emplace_back(cx * side + cy, j);
    }
    std::sort(entries.begin(), entries.end());
    for (std::size_t first = 0; first < entries.size();) {
        std::size_t last = first;
        while (last < entries.size() && entries[last].first == entries[first].first) ++last;
        for (std::size_t p = first; p < last; ++p)
            for (std::size_t q = p + 1; q < last; ++q) {
                const int i = std::min(entries[p].second, entries[q].second);
                const int j = std::max(entries[p].second, entries[q].second);
                if (j - i <= 1 || j - i == n - 1) continue;  // neighbours share a particle
                if (segment_distance(x.col(i), x.col(wrap(i + 1, n)), x.col(j), x.col(wrap(j + 1, n))) == 0)
                    return std::make_pair(i, j);
            }
        first = last;
    }
    return std::nullopt;
}

SelfNeighbours::SelfNeighbours(const Points& x, double neighbour_arc_m)
    : n_(static_cast<int>(x.cols())), neighbour_arc_m_(neighbour_arc_m), arc_(n_ + 1, 0.0) {
    for (int j = 0; j < n_; ++j) {
        const double e = edge(x, j).norm();
        arc_[j + 1] = arc_[j] + e;
        longest_ = std::max(longest_, e);
    }
}

bool SelfNeighbours::edges_apart(int i, int j, double neighbour_arc_m) const {
    if (i > j) std::swap(i, j);
    const int apart = j - i;
    if (apart <= 2 || n_ - apart <= 2) return false;
    // The arc between the two edges, either way round.
    const double between = std::min(arc_[j] - arc_[i + 1], length() - (arc_[j + 1] - arc_[i]));
    return between >= neighbour_arc_m;
}

double min_self_distance(const Points& x, double neighbour_arc_m) {
    const int n = static_cast<int>(x.cols());
    if (n < 4) return std::numeric_limits<double>::infinity();
    const SelfNeighbours neighbours(x, neighbour_arc_m);
    const double longest = neighbours.longest_edge();
    if (!std::isfinite(neighbours.length())) return 0.0;  // no distance to speak of
    auto skipped = [&](int i, int j) { return !neighbours.edges_apart(i, j); };
    const double x0 = x.row(0).minCoeff(), y0 = x.row(1).minCoeff();
    const double extent = std::max(x.row(0).maxCoeff() - x0, x.row(1).maxCoeff() - y0);
    // A cell no smaller than an edge: every pair nearer than one cell sits in the same or
    // neighbouring cells, as each edge is entered in every cell its bounding box touches.
    // At most a million cells a side, so the cell index always fits (any cell gives the exact
    // minimum; the size only sets the work).
    double cell = std::max({2 * longest, neighbour_arc_m, 1e-12, extent * 1e-6});
    std::unordered_map<long long, std::vector<int>> grid;
    for (;;) {
        const long long side = static_cast<long long>(extent / cell) + 2;
        grid.clear();
        grid.reserve(static_cast<std::size_t>(2 * n));
        auto key = [&](long long cx, long long cy) { return cx * (side + 2) + cy; };
        std::vector<std::array<long long, 4>> boxes(n);
        for (int j = 0; j < n; ++j) {
            const Eigen::Vector2d a = x.col(j), b = x.col(wrap(j + 1, n));
            const long long ax = static_cast<long long>((std::min(a.x(), b.x()) - x0) / cell);
            const long long bx = static_cast<long long>((std::max(a.x(), b.x()) - x0) / cell);
            const long long ay = static_cast<long long>((std::min(a.y(), b.y()) - y0) / cell);
            const long long by = static_cast<long long>((std::max(a.y(), b.y()) - y0) / cell);
            boxes[j] = {ax, bx, ay, by};
            for (long long cx = ax; cx <= bx; ++cx)
                for (long long cy = ay; cy <= by; ++cy) grid[key(cx, cy)].push_back(j);
        }
        double nearest = std::numeric_limits<double>::infinity();
        std::vector<int> seen(n, -1);
        for (int i = 0; i < n; ++i) {
            const auto& [ax, bx, ay, by] = boxes[i];
            for (long long cx = ax - 1; cx <= bx + 1; ++cx)
                for (long long cy = ay - 1; cy <= by + 1; ++cy) {
                    const auto it = grid.find(key(cx, cy));
                    if (it == grid.end()) continue;
                    for (int j : it->second) {
                        if (j <= i || seen[j] == i || skipped(i, j)) continue;
                        seen[j] = i;
                        nearest = std::min(nearest, segment_distance(x.col(i), x.col(wrap(i + 1, n)),
                                                                     x.col(j), x.col(wrap(j + 1, n))));
                    }
                }
        }
        // Exact when the nearest pair found is within a cell; otherwise a nearer pair may lie
        // further out in the grid: coarsen and look again (the whole ring in one cell at last).
        if (nearest <= cell || cell > 2 * extent) return nearest;
        cell *= 4;
    }
}

}  // namespace ringjump
