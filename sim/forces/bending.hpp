// Bending of the strip, eq. (2): a torsional Voigt element at each particle. Its spring is a
// potential (energy and forces); its damper acts in the implicit velocity stage
// (velocity_stage.hpp), from the turning rates and their gradients here.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/model/state.hpp>

namespace ringjump {

// Turning angles and their gradients at one configuration, computed once a step and shared by
// the spring forces, the stored energy and the dampers.
struct BendingGeometry {
    Eigen::VectorXd theta;                 // turning angle minus its rest value 2 pi / N
    std::vector<TurningGradient> gradient;  // of the turning angle at each particle

    void compute(const Model& model, const Points& x);
    // Stored bending energy above the circle: sum 1/2 k_bend theta_j^2 (NOTES item 2).
    [[nodiscard]] double energy(const Model& model) const;

private:
    Points edges_, edge_gradients_;  // scratch of compute()
};

// The energy of turning angles theta (above the circle's): sum 1/2 k_j theta_j^2, k_j each
// turning's (all k_bend on a uniform ring).
double bending_energy_of_angles(const Model& model, const Eigen::VectorXd& theta);

// Adds the spring forces -dU/dx: torque k theta_j turned into the three forces of eq. (2),
// which are exactly -k theta_j times the gradient of the turning angle.
void add_bending_forces(const Model& model, const BendingGeometry& geometry, Points& force);
// d(theta_j)/dt for the given velocities.
void bending_rates(const BendingGeometry& geometry, const Points& v, Eigen::VectorXd& rates);

// Conveniences on raw positions (tests, shapes); they compute the geometry each call.
double bending_energy(const Model& model, const Points& x);
void add_bending_forces(const Model& model, const Points& x, Points& force);
Eigen::VectorXd bending_rates(const Points& x, const Points& v);

}  // namespace ringjump
