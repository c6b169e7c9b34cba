// Self-contact of the strip in the dynamics: non-adjacent parts push apart when closer than the
// strip's thickness, and a watch that finds such parts, cheaply when the ring is far from itself.
//
// The law, for a particle p and a segment (a, b) of the ring that is not its neighbour
// (SelfNeighbours), p's closest point on it q = (1 - s) a + s b at distance d along the normal
// n = (p - q) / d: a Voigt element like the ground's across the strip's thickness t, with the
// overlap delta = t - d. Over a step its impulse on p is
//   P = dt k delta0+ + b (delta1 - delta0+),  delta1 = delta0 - dt w+,  P >= 0 (never pulls),
// with delta0+ = max(delta0, 0) and w = n . (v_p - (1 - s) v_a - s v_b) the rate at which the
// pair separates: the spring at the overlap now, the damper on the overlap after the drift
// (backward Euler), as the ground's (velocity_stage.hpp). p receives P n, a and b -(1 - s) P n
// and -s P n: no net force, and no net moment (every force lies on the line through p and q).
// A pair within reach (SelfContactWatch) but not yet overlapping feels only the damper on the
// overlap the step would make, so a pair arriving fast is met where it arrives.
//
// It acts through the implicit velocity stage (integrator.cpp): the stage is solved once
// without it; its answer to a unit impulse of each pair (VelocityStage::response: through the
// bending dampers, the edges and the ground as the stage has them) gives the pairs' compliance,
// with which the pairs' laws are solved together (backward Euler, as the ground's); then the
// stage is solved again from the velocities with the pairs' impulses. A pair is then stopped as
// the whole strand it belongs to is, not only its three particles (with its own mass alone,
// m / (1 + (1 - s)^2 + s^2), the bending dampers handed most of the approach back, and a cup
// that folds onto itself at 0.22 J came within 6 um of crossing).
//
// Constants: the ground's per-particle k_ground and b_ground (steel on steel, as stiff as the
// ground measured, heavily overdamped: zeta = b / (2 sqrt(k m / 2)) = 83 at N = 64, and stable
// at any step: dt^2 k / mu < 4 + 2 dt b / mu holds by a factor of 100 at the default step). A
// line contact of two strands has pairs both ways (each strand's particles against the other's
// segments), so its stiffness per length is about twice the ground's.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/points.hpp>

namespace ringjump {

// A particle near a segment that is not its neighbour.
struct SelfContactPair {
    int particle = 0;
    int segment = 0;          // from particle `segment` to the next
    double weight = 0;        // s: the closest point is (1 - s) x_segment + s x_segment+1
    double distance_m = 0;    // |p - q|
    Eigen::Vector2d normal;   // (p - q) / d, from the segment to the particle
};

// Every pair of a particle and a segment apart from it (SelfNeighbours with the neighbour arc
// of the thickness, or of the pair's distance where that is larger) closer than reach_m. Where a particle is nearest to a vertex it is one
// pair, not one per segment meeting there: a pair whose closest point is the end of its
// segment gives way to the next segment when that one is apart from the particle too. Not
// quadratic: segments are binned in a grid of cells no smaller than reach_m.
std::vector<SelfContactPair> near_self_pairs(const Points& x, double thickness_m, double reach_m);

// The law's constants over a step.
struct SelfContactLaw {
    double mass = 0, dt = 0;
    double k = 0, b = 0;       // per pair, N/m and N s/m
    double thickness_m = 0;
};
SelfContactLaw self_contact_law(const Model& model, double dt);

// One pair's impulse P (N s, along its normal) from its separation rate w before the impulse,
// its effective mass mu and its distance: the element's P with w+ = w + P / mu, 0 if it would
// pull.
double self_contact_impulse(const SelfContactLaw& law, double distance_m, double separation_rate,
                            double effective_mass);
// The pair's effective mass for an impulse along its normal: m / (1 + (1 - s)^2 + s^2).
double pair_effective_mass(double particle_mass, double weight);

// Spring energy of overlapping pairs, sum of k (t - d)^2 / 2 over pairs with d < t.
double self_contact_energy(const SelfContactLaw& law, const std::vector<SelfContactPair>& pairs);
double self_contact_energy(const Model& model, const Points& x);

// What self-contact did in one step.
struct SelfContactStep {
    int pairs = 0;             // pairs that pushed
    double impulse_Ns = 0;     // sum of their impulses
};

// The pairs' separation rates w = n . (v_p - (1 - s) v_a - s v_b) at velocities v.
Eigen::VectorXd separation_rates(const std::vector<SelfContactPair>& pairs, const Points& v);
// Adds each pair's impulse P_i (along its normal, split onto the segment) to `impulse`.
void add_pair_impulses(const std::vector<SelfContactPair>& pairs, const Eigen::VectorXd& P,
                       Points& impulse);
// How the pairs' rates answer their impulses when the particles are free: the matrix
// G M^-1 G^T, with rows of G the pairs' rates (diagonal: 1 / pair_effective_mass).
Eigen::MatrixXd free_compliance(const std::vector<SelfContactPair>& pairs, int particles,
                                double particle_mass);
// Every pair's impulse, given the rates the pairs would have without any (free_rate) and how
// they answer the impulses (compliance, symmetric positive semi-definite): each pair's law
// with w+ = free_rate + compliance P, solved together by projected Gauss-Seidel sweeps.
Eigen::VectorXd solve_self_contact(const SelfContactLaw& law, const std::vector<SelfContactPair>& pairs,
                                   const Eigen::MatrixXd& compliance, const Eigen::VectorXd& free_rate);
SelfContactStep summarise(const Eigen::VectorXd& P);

// The watch: finds the pairs within reach at each configuration it is shown, checking the ring's
// distance to itself only when it could have closed. Distances are unchanged by a translation,
// and a particle's distance to a segment changes by at most the largest displacement of the
// particles relative to the centre of gravity, twice (the particle, the segment). So after a
// check at distance D, the ring is at least D - 2 delta from itself while delta is the largest
// displacement since: it is checked again when that could be within reach or could have
// brought its clearance (distance - t) below (1 - kClearanceResolution) of the checked one. So
// the smallest clearance over the checks is the run's, exactly when it is below t, and above
// it the run's lies between half of it and it. (At 0.1 the paper's 12 scenes checked 148 times
// a run, 1076 steps, and ran 17 % slower; at 0.5, 32 times: ring shapes bring edges three apart
// within 10 mm, and the push-off moves them by millimetres.)
class SelfContactWatch {
public:
    static constexpr double kClearanceResolution = 0.5;
    // Shows the watch a configuration with velocities v, before a step dt (0: unknown); the
    // pairs within reach are then pairs(). The reach is 2 t, or more where the particles move
    // fast: t plus twice what any pair could close in a step (2 dt max |v_j - v_cog|), so that
    // a pair arriving fast is met by the damper where it arrives, not a step late.
    void observe(const Model& model, const Points& x, const Points& v, double dt);
    // The distance found if observe() checked, else nothing (no pair within reach).
    [[nodiscard]] std::optional<double> checked_distance() const { return checked_; }
    [[nodiscard]] const std::vector<SelfContactPair>& pairs() const { return pairs_; }
    void reset() { reference_.resize(2, 0); }

private:
    Points reference_;               // positions at the last check, less their centre of gravity
    double reference_distance_ = 0;  // the distance to itself then
    std::optional<double> checked_;
    std::vector<SelfContactPair> pairs_;
};

}  // namespace ringjump
