#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

Eigen::Vector2d centre_of_gravity(const Points& x) { return x.rowwise().mean(); }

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

namespace {

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (a + t * ab - p).norm();
}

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

}  // namespace ringjump
