// Initial shapes: a ring built from a curvature profile at a stored energy (the family every
// optimisation searches), the `oval`, and shapes read from CSV; their validity as numbers.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/shapes/profile.hpp>
#include <ringjump/sim/model/state.hpp>
#include <ringjump/sim/shapes/polygons.hpp>
#include <ringjump/sim/shapes/threads.hpp>

namespace ringjump {

// The circle squashed top and bottom by the second Fourier mode of curvature,
// theta_j = -a cos(4 pi j / N) (the fourier profile a_2 = -1), with a set so the stored energy
// is `stored_energy_J`; it closes by its two-fold symmetry. Energy 0 gives the circle. Throws
// InputError when the shape is not valid (touches itself, yields). No gap: the ring's.
Points oval_shape(const Model& model, double stored_energy_J,
                  std::optional<double> self_gap_m = std::nullopt);

// The paper's strip (model.hpp, PhysicalConstants): its yield strain and thickness.
constexpr double kDefaultYieldStrain = PhysicalConstants{}.yield_strain;
constexpr double kStripThickness_m = PhysicalConstants{}.strip_thickness_m;

// A shape to build: the profile f, its stored energy, and what makes it usable.
struct ShapeSpec {
    CurvatureProfile profile;
    double stored_energy_J = 0.0793;
    // The validity limits, each the ring's (the model's constants, shape_limits) unless set here.
    // The strip's surface strain |kappa| t / 2 may not pass the yield strain. The strip is taken
    // as straight when unstressed (the paper's eq. 1 counts the circle's own bending), so the
    // strain is that of the whole curvature, not of its change from the circle.
    std::optional<double> self_gap_m;
    std::optional<double> yield_strain;
    std::optional<double> thickness_m;
    // A shape whose centre of gravity is not above its support: rotate it to the orientation
    // it would rest in (true), or reject it (false).
    bool rotate_to_rest = true;
};

// A spec's validity limits on a model: the spec's own where it sets them, else its ring's.
struct ShapeLimits {
    double self_gap_m = 0;
    double yield_strain = 0;
    double thickness_m = 0;
};
ShapeLimits shape_limits(const ShapeSpec& spec, const Model& model);

// How far a built shape is from each validity limit, as numbers (positive margins are valid).
struct ShapeValidity {
    bool closed = false;          // closure and energy equations solved
    double closure_gap_m = 0;      // |end - start| of the polygon after solving
    double energy_error = 0;       // relative
    double self_clearance_m = 0;   // nearest approach to itself minus the gap (>= 0 valid)
    double strain_margin = 0;      // yield strain minus the largest surface strain (>= 0 valid)
    double max_strain = 0;
    double stand_offset_m = 0;     // horizontal distance of the centre of gravity outside its
                                   // support as built (0 when it stands)
    bool rotated = false;          // turned to its resting orientation
    // A thread-held shape that cannot be built as held (a slack thread, a thread through the
    // strip, the knot outside): why, and by how much in metres (threads.hpp, hold_problems).
    std::string hold_problem;
    double hold_violation_m = 0;
    [[nodiscard]] bool valid() const;
    // Why the shape is invalid; empty when valid.
    [[nodiscard]] std::string problems() const;
};

struct ShapeResult {
    Points position;          // on the ground, at rest (meaningful when validity.closed)
    Eigen::VectorXd theta;    // bending angles (turning minus 2 pi / N)
    double amplitude = 0;     // A: theta = A f + closure terms, on the free particles
    double closure[3] = {0, 0, 0};  // c0, c1, d1 of the closure terms c0 + c1 cos + d1 sin
    ShapeValidity validity;
    // A thread-held shape: its threads and knot, in the frame of `position`.
    std::optional<ThreadHold> hold;
};

// Builds the shape without throwing for an invalid result: the validity numbers say how far it
// is from valid (what an optimiser needs). Throws InputError only for a malformed spec.
//
// theta_j = A f(u_j) + c0 + c1 cos(2 pi u_j) + d1 sin(2 pi u_j) on free particles, and
// -2 pi / N (straight) on particles of a flat run. Four equations fix A, c0, c1, d1: the turning
// adds up to 2 pi, the polygon closes (x and y), and sum 1/2 k theta^2 equals the stored
// energy; Newton's method solves them to rounding (closure 1e-15 m, energy 1e-14).
//
// A thread layout (basis threads) is built instead as its equilibrium at the stored energy
// (hold_at_energy), placed with its lowest particle on the ground; `closed` says whether the
// equilibrium was found, `hold_problem` why it cannot be held as laid out.
ShapeResult build_shape(const Model& model, const ShapeSpec& spec);

// Builds the shape and throws InputError saying why when it is not valid.
Points make_shape(const Model& model, const ShapeSpec& spec, const std::string& what);

}  // namespace ringjump
