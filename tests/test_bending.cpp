#include <gtest/gtest.h>

#include "bending.hpp"
#include "geometry.hpp"
#include "helpers.hpp"

namespace ringjump {
namespace {

using testing::paper_model;

TEST(Bending, ForcesAreMinusTheGradientOfTheEnergy) {
    const Model model = paper_model(32);
    Points x = oval_shape(model, 0.05);
    x += 2e-4 * Points::Random(2, 32);
    Points force = Points::Zero(2, 32);
    add_bending_forces(model, x, force);
    const double h = 1e-8;
    double worst = 0;
    for (int j = 0; j < 32; ++j)
        for (int axis = 0; axis < 2; ++axis) {
            Points plus = x, minus = x;
            plus(axis, j) += h;
            minus(axis, j) -= h;
            const double numeric =
                -(bending_energy(model, plus) - bending_energy(model, minus)) / (2 * h);
            worst = std::max(worst, std::abs(force(axis, j) - numeric));
        }
    EXPECT_LT(worst, 1e-6 * force.cwiseAbs().maxCoeff());
}

TEST(Bending, CircleStoresNothingAndTheOvalWhatItWasGiven) {
    const Model model = paper_model(64);
    EXPECT_NEAR(bending_energy(model, oval_shape(model, 0.0)), 0.0, 1e-20);
    EXPECT_NEAR(bending_energy(model, oval_shape(model, 0.0793)), 0.0793, 1e-12);
}

}  // namespace
}  // namespace ringjump
