// Rings as polygons: the ring of given bending angles, placed on the ground, a traced shape
// checked and moved onto exact edge lengths, the convex hull.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>

namespace ringjump {

// Closest a ring may come to itself by default: the strip's thickness plus a margin of the same
// size, so two touching layers of strip are never mistaken for a valid shape (the paper's strip:
// 0.3 mm).
constexpr double self_gap_of_strip(double thickness_m) { return 2 * thickness_m; }
constexpr double kDefaultSelfGap_m = self_gap_of_strip(PhysicalConstants{}.strip_thickness_m);

// The polygon with edges of length l whose turning angle at particle j is
// rest_turning + theta(j). Particle 0 sits at the bottom with its two edges symmetric about the
// vertical, so a profile symmetric in j <-> -j gives a left-right symmetric ring. The result is
// not placed; it closes only if the angles are such that it does.
Points ring_from_bending_angles(const Model& model, const Eigen::VectorXd& theta);

// Indices of the convex hull of the particles, counterclockwise.
std::vector<int> convex_hull_indices(const Points& x);

// Translates so the lowest particle is at y = 0 and the centre of gravity at x = 0.
void place_on_ground(Points& x);

// Checks a traced shape against a model with as many particles: equal edges within
// `edge_tolerance` (relative) of l, counterclockwise, not touching itself; then moves it the
// least distance onto exact edge lengths and places it on the ground. Throws InputError. No gap:
// the ring's.
Points prepare_traced_shape(const Model& model, const Points& raw, const std::string& source,
                            double edge_tolerance = 0.02, std::optional<double> self_gap_m = std::nullopt);

// InputError naming `what` when the ring comes closer to itself than `self_gap_m` (neighbours
// along the strip skipped: self_neighbour_arc).
void require_clear_of_itself(const Points& x, double self_gap_m, const std::string& what);
// The least-distance move of `raw` onto exact edge lengths l (SHAKE), not placed; InputError
// naming `source` when it cannot be done.
Points project_onto_edge_lengths(const Model& model, const Points& raw, const std::string& source);

}  // namespace ringjump
