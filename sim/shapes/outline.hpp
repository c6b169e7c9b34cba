// Traced outlines (issue #17): any closed outline, in metres or millimetres, either direction,
// unevenly spaced, turned into a ring's particles at equal arc length, with a report of how far
// they lie from it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>
#include <ringjump/sim/shapes/polygons.hpp>

namespace ringjump {

// Most points an outline may have: an image's trace of 1e6 points, with room. Its file must
// still fit the input file limit (64 MiB: about 1.5e6 lines at full precision).
inline constexpr int kMaxOutlinePoints = 2'000'000;
// Least points of an outline: as few as a ring may have particles.
inline constexpr int kMinOutlinePoints = 8;
// How far the outline's perimeter may be from the ring's circumference pi d and still be scaled
// to it: a trace measured to about 1 %; beyond, the outline is of another ring (or another unit).
inline constexpr double kPerimeterTolerance = 0.02;

// Metres per unit of coordinates given in `units` ("m" or "mm"); InputError naming `where`.
double metres_per_unit(const std::string& units, const std::string& where);

// An outline made ready to resample: metres, counterclockwise, consecutive points distinct.
struct Outline {
    Points points;              // closed implicitly: the last point joins the first
    int points_read = 0;        // as given
    int points_dropped = 0;     // repeats of the point before (the last repeating the first too)
    bool turned_round = false;  // it was given clockwise
};

// The outline of `raw` (in units of `metres_per_unit`): finite coordinates; repeats dropped
// (a point within 1e-12 of the outline's size of the one before); at least 8 points left;
// closed (the gap from the last point back to the first at most twice the longest other step,
// or it is an open trace); not crossing itself; listed clockwise, it is reversed keeping the
// first point first. InputError naming `source` for anything else.
Outline clean_outline(const Points& raw, double metres_per_unit, const std::string& source);

// `n` points at equal arc length along the closed polygon `outline`, the first at its first
// point, the rest counterclockwise as it runs.
Points resample_at_equal_arc(const Points& outline, int n);

// The closed outline smoothed for a noisy trace: each coordinate convolved over arc length with
// a periodic Gaussian of standard deviation `width_m` (cut at 5 widths), on the outline resampled
// at equal steps of width / 4 (at most 2^21 of them). Returns those points. A circle of radius
// R shrinks by exp(-w^2 / 2 R^2) (the scaling to the circumference puts it back); detail finer
// than the width is gone. InputError unless 0 < width <= the perimeter / 8.
Points smooth_outline(const Points& outline, double width_m, const std::string& source);

// The largest distance between two closed polygons, either way (the Hausdorff distance): how
// far a point of either is from the other, at most. Sampled at every vertex of the finer and at
// 32 points an edge of the coarser (edge midpoints among them), nearest points found on a grid:
// exact for the largest distance at a vertex or an edge midpoint (a circle's chord's sagitta),
// else to second order in the sampling step.
double largest_distance(const Points& a, const Points& b);

// What was done to an outline to make a ring of it.
struct ResampleReport {
    int points_in = 0;        // read
    int points_used = 0;      // after dropping repeats
    int particles = 0;        // out
    bool turned_round = false;  // given clockwise
    double smooth_m = 0;      // Gaussian width applied (0: none)
    double perimeter_m = 0;   // of the outline (smoothed), in metres, before scaling
    double scale = 1;         // applied so the perimeter is the ring's circumference pi d
    // Largest distance between the particles' polygon (on exact edges) and the outline scaled
    // by `scale` (largest_distance), in the outline's frame.
    double max_distance_m = 0;
    double stored_energy_J = 0;  // bending energy of the particles above the circle
    std::vector<std::string> notes;  // what a user should be told (turned round, scaled by more than 1e-6)
};

struct TracedRing {
    Points position;  // on exact edge lengths, on the ground
    ResampleReport report;
};

// The ring of `model` following the outline: smoothed if `smooth_m` is given; scaled to the
// circumference when its perimeter is within 2 % of it (InputError beyond, giving the diameter
// it fits); resampled to model.particles at equal arc length; moved the least distance onto
// exact edge lengths; checked clear of itself by `self_gap_m` (none: the ring's strip's gap);
// placed on the ground.
TracedRing ring_from_outline(const Model& model, const Outline& outline,
                             std::optional<double> smooth_m, const std::string& source,
                             std::optional<double> self_gap_m = std::nullopt);

}  // namespace ringjump
