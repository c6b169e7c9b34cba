// Pure geometry of a closed polygon: edges, turning angles and their gradients, centre of
// gravity, orientation and self-intersection. No forces, no constants.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

#include <ringjump/sim/model/state.hpp>

namespace ringjump {

// Index j of a ring of n, cyclically. The hot loops ask only for neighbours (j +- 1, 2), so a
// compare usually replaces the division.
inline int wrap(int j, int n) {
    if (j >= 0 && j < n) return j;
    if (j < 0 && j >= -n) return j + n;
    if (j >= n && j < 2 * n) return j - n;
    return ((j % n) + n) % n;
}

// Edge j runs from particle j to particle j + 1.
inline Eigen::Vector2d edge(const Points& x, int j) {
    const int n = static_cast<int>(x.cols());
    return x.col(wrap(j + 1, n)) - x.col(j);
}

// Left normal of a vector scaled by 1/|e|^2: the gradient of the edge's direction angle
// atan2(e_y, e_x) with respect to e.
inline Eigen::Vector2d angle_gradient(const Eigen::Vector2d& e) {
    return Eigen::Vector2d(-e.y(), e.x()) / e.squaredNorm();
}

// Signed turning angle at particle j, from edge j-1 to edge j (positive: turning left, as on a
// counterclockwise circle). The circle of N particles turns 2 pi / N at each.
double turning_angle(const Points& x, int j);
Eigen::VectorXd turning_angles(const Points& x);

// Gradient of turning_angle(x, j) with respect to particles j-1, j, j+1 (these sum to zero:
// the angle does not change under translation).
struct TurningGradient {
    Eigen::Vector2d previous, self, next;
};
TurningGradient turning_gradient(const Points& x, int j);

// The centre of gravity of particles of equal masses, or of `masses` (one per particle) when
// given; of velocities v, the centre's velocity.
Eigen::Vector2d centre_of_gravity(const Points& x, const Eigen::VectorXd* masses = nullptr);
// The ring's angular velocity about its centre of gravity [rad/s, counterclockwise positive]:
// its angular momentum over its moment of inertia there (equal masses unless given); 0 for a
// ring gathered at one point.
double spin_rate(const Points& x, const Points& v, const Eigen::VectorXd* masses = nullptr);
double signed_area(const Points& x);  // positive when counterclockwise
double perimeter(const Points& x);

// Distance from p to the segment from a to b (a point when a = b).
double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// Smallest distance between two edges that are not neighbours (share no particle, nor are next
// but one), 0 when two such edges cross. A measure of how far the polygon is from touching itself.
double min_self_distance(const Points& x);
// The same with neighbours skipped by arc length too: edges less than `neighbour_arc_m` apart
// along the ring (the shorter way) say nothing about self-contact, however many particles lie
// between them (a finely sampled ring has many). Not quadratic: edges are binned in a grid and
// only nearby bins compared, the grid coarsened until the nearest pair is found; the result is
// exactly the minimum over the pairs considered.
double min_self_distance(const Points& x, double neighbour_arc_m);
// Two edges of the closed polygon that cross or touch (sharing no particle), as their indices
// i < j; nothing when it is simple. For outlines of millions of points: edges are sorted into
// grid cells about two typical edges wide and only those sharing a cell compared (O(n log n)).
std::optional<std::pair<int, int>> find_self_crossing(const Points& x);
// Which parts of a ring are far enough apart along it to touch each other: edges that share no
// particle, are not next but one, and are at least `neighbour_arc_m` apart along the ring (the
// shorter way). min_self_distance and the dynamics' self-contact (self_contact.hpp) both ask it.
class SelfNeighbours {
public:
    SelfNeighbours(const Points& x, double neighbour_arc_m);
    [[nodiscard]] bool edges_apart(int i, int j) const { return edges_apart(i, j, neighbour_arc_m_); }
    // The same at another arc (a pair judged at a distance larger than the gap).
    [[nodiscard]] bool edges_apart(int i, int j, double neighbour_arc_m) const;
    // Particle p against edge k: apart when either edge ending at p is apart from k, so that
    // the pairs of a particle and an edge meet the same pairs of edges as min_self_distance.
    [[nodiscard]] bool particle_apart(int p, int k) const { return particle_apart(p, k, neighbour_arc_m_); }
    [[nodiscard]] bool particle_apart(int p, int k, double neighbour_arc_m) const {
        return edges_apart(wrap(p - 1, n_), k, neighbour_arc_m) || edges_apart(p, k, neighbour_arc_m);
    }
    [[nodiscard]] double length() const { return arc_[n_]; }
    [[nodiscard]] double longest_edge() const { return longest_; }

private:
    int n_;
    double neighbour_arc_m_;
    std::vector<double> arc_;  // arc length at each particle, and of the whole ring
    double longest_ = 0;
};

// Arc length within which two parts of a strip cannot be judged to touch by a gap of `gap_m`:
// folding back onto itself at that distance takes at least a half-turn of diameter gap_m.
inline double self_neighbour_arc(double gap_m) { return 0.5 * 3.14159265358979323846 * gap_m; }

}  // namespace ringjump
