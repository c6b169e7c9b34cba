// Bending of the strip, eq. (2): a torsional Voigt element at each particle. Its spring is a
// potential (energy and forces); its damper is applied implicitly as a velocity stage.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <vector>

#include "model.hpp"
#include "state.hpp"

namespace ringjump {

// theta_j = turning angle at j minus its rest value 2 pi / N.
Eigen::VectorXd bending_angles(const Model& model, const Points& x);

// Stored bending energy above the circle: sum 1/2 k_bend theta_j^2 (NOTES item 2).
double bending_energy(const Model& model, const Points& x);

// Adds the spring forces -dU/dx: torque k theta_j turned into the three forces of eq. (2),
// which are exactly -k theta_j times the gradient of the turning angle.
void add_bending_forces(const Model& model, const Points& x, Points& force);

// d(theta_j)/dt for the given velocities.
Eigen::VectorXd bending_rates(const Points& x, const Points& v);

// The bending damper, backward Euler: solves (M + dt b J^T J) v+ = M v- with J the Jacobian of
// the turning angles at x. Explicitly the damper would limit the step to about m l^2 / (8 b),
// 1e-5 s at the paper's constants and far less for finer rings or stronger damping.
// Through Woodbury the solve is one sparse N x N system, (I + dt b/m J J^T) mu = dt b J v-,
// then v+ = v- - J^T mu / m; J J^T is cyclic pentadiagonal. Keeps its factorisation buffers.
class BendingDamper {
public:
    void apply(const Model& model, const Points& x, double dt, Points& v);

    // Forget the analysed sparsity pattern (the particle count may change).
    void reset() { analysed_ = false; }

private:
    Eigen::SparseMatrix<double> system_;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
    std::vector<Eigen::Triplet<double>> entries_;
    bool analysed_ = false;
};

}  // namespace ringjump
