// The fixed edge length l between neighbouring particles, enforced exactly (RATTLE):
// positions by SHAKE after each drift, velocities by projection onto the constraint tangent.
#pragma once

#include <Eigen/Core>

#include <ringjump/sim/model/cyclic_band.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump {

// With g_k = (|e_k|^2 - l^2) / 2 and M = m I, both projections solve with A = G M^-1 G^T,
// a cyclic tridiagonal SPD matrix at the reference positions, factorised once per step: the
// factorisation at the end of one step serves the next step's SHAKE.
class EdgeConstraints {
public:
    // Factorise A at positions x (call before the first project_positions).
    void factorize(const Model& model, const Points& x);

    // Moves x_new along M^-1 G(x_ref)^T lambda until every edge has length l to `tolerance`
    // (relative, on |e|^2, but never below the rounding of edges at |x|), x_ref being the
    // positions last factorised. `multipliers` holds the last step's lambda as the first guess
    // (the tension changes little from step to step; empty: none) and this one's on return.
    // Returns false when it does not converge in a few iterations (the step was far too large),
    // and then empties `multipliers`.
    bool project_positions(const Model& model, Points& x_new, Eigen::VectorXd& multipliers,
                           double tolerance = 1e-13);

    // Adds scale times the displacement of the projection with these multipliers to v: with
    // scale 1 / dt, the velocity change of the position step. Summed from the multipliers
    // rather than taken as a difference of positions, it carries no rounding of |x| / dt, and it
    // is a sum of central impulses, so it keeps the momenta exactly.
    void add_projection(const Model& model, const Eigen::VectorXd& multipliers, double scale,
                        Points& v) const;

    // Removes from v the component that would change edge lengths at x (the positions last
    // factorised): v -= M^-1 G^T mu with A mu = G v.
    void project_velocities(const Model& model, Points& v);

private:
    Points reference_edges_;  // e_k at the factorised positions
    CyclicBandSolver solver_;
    Eigen::VectorXd work_;
};

// Largest |(|e_k| / l) - 1| over the edges.
double max_edge_strain(const Model& model, const Points& x);

}  // namespace ringjump
