// Initial shapes: a ring built from its turning angles, the `oval`, and shapes read from CSV.
// (The full curvature-profile family comes with the shape presets.)
#pragma once

#include <Eigen/Core>
#include <string>

#include "model.hpp"
#include "state.hpp"

namespace ringjump {

// Closest a ring may come to itself by default: the strip's thickness (0.15 mm) plus a margin
// of the same size, so two touching layers of strip are never mistaken for a valid shape.
constexpr double kDefaultSelfGap_m = 2 * 0.15e-3;

// The polygon with edges of length l whose turning angle at particle j is
// rest_turning + theta(j). Particle 0 sits at the bottom with its two edges symmetric about the
// vertical, so a profile symmetric in j <-> -j gives a left-right symmetric ring. The result is
// not placed; it closes only if the angles are such that it does.
Points ring_from_bending_angles(const Model& model, const Eigen::VectorXd& theta);

// Translates so the lowest particle is at y = 0 and the centre of gravity at x = 0.
void place_on_ground(Points& x);

// The circle squashed top and bottom by the second Fourier mode of curvature,
// theta_j = -a cos(4 pi j / N), with a set so the stored energy is `stored_energy_J` (exactly:
// sum 1/2 k a^2 cos^2 = k a^2 N / 4). It closes exactly by its two-fold symmetry. Throws
// InputError when the ring would come closer to itself than `self_gap_m`.
Points oval_shape(const Model& model, double stored_energy_J,
                  double self_gap_m = kDefaultSelfGap_m);

// Reads particle coordinates (header `x,y`, one particle a line, metres, counterclockwise).
// Throws InputError naming the file and line for anything malformed. Returns the raw points.
Points read_shape_csv(const std::string& path);

// Checks a traced shape against a model with as many particles: equal edges within
// `edge_tolerance` (relative) of l, counterclockwise, not touching itself; then moves it the
// least distance onto exact edge lengths and places it on the ground. Throws InputError.
Points prepare_traced_shape(const Model& model, const Points& raw, const std::string& source,
                            double edge_tolerance = 0.02, double self_gap_m = kDefaultSelfGap_m);

void write_shape_csv(const std::string& path, const Points& x);

}  // namespace ringjump
