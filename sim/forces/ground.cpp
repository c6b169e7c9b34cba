#include <ringjump/sim/forces/ground.hpp>

#include <algorithm>
#include <cmath>

namespace ringjump {

double ground_spring_energy(const Model& model, const Points& x) {
    double energy = 0;
    for (int j = 0; j < x.cols(); ++j) {
        const double depth = penetration(x(1, j));
        energy += 0.5 * model.k_ground * depth * depth;
    }
    return energy;
}

void add_ground_spring_forces(const Model& model, const Points& x, Points& force) {
    for (int j = 0; j < x.cols(); ++j) force(1, j) += model.k_ground * penetration(x(1, j));
}

}  // namespace ringjump
