#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/step/integrator.hpp>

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

// Mode n of the discrete ring (N particles of mass m, edges l, bending springs k at each
// particle), linearised about the circle. Perturbing the edges' directions by
// alpha_k = cos(n phi_k+1/2), phi_k+1/2 the angle of edge k's midpoint, keeps every edge length
// and closes the ring for 2 <= n <= N / 2; by the ring's symmetry under a shift of the
// particles it is an exact mode, so its frequency is the Rayleigh quotient
//   omega^2 = k sum_j (alpha_j - alpha_j-1)^2 / (m sum_j |q_j - mean q|^2),
// q_j the particles' displacement per unit amplitude, q_j - q_j-1 = -l alpha_j-1 e_r(phi_j-1/2).
double discrete_mode_frequency(int particles, int n, double m, double l, double k) {
    auto alpha = [&](int edge) { return std::cos(n * 2 * kPi * (edge + 0.5) / particles); };
    std::vector<Eigen::Vector2d> q(particles, Eigen::Vector2d::Zero());
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int j = 1; j < particles; ++j) {
        const double phi = 2 * kPi * (j - 0.5) / particles;
        q[j] = q[j - 1] - l * alpha(j - 1) * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    for (const Eigen::Vector2d& p : q) mean += p / particles;
    double kinetic = 0, potential = 0;
    for (int j = 0; j < particles; ++j) {
        kinetic += (q[j] - mean).squaredNorm();
        const double turning = alpha(j) - alpha((j + particles - 1) % particles);
        potential += turning * turning;
    }
    return std::sqrt(k * potential / (m * kinetic));
}

// The turning angle at particle 0 (minus its rest value) of a ring vibrating in mode 2 in free
// flight, sampled every step: the oval at a micro-joule (amplitude 1e-3 rad), 1 m up, at rest.
std::vector<double> mode_two_swing(const Model& model, double dt, double seconds) {
    RingState state{oval_shape(model, 1e-6), Points::Zero(2, model.particles), 0.0};
    state.position.row(1).array() += 1.0;
    Integrator integrator;
    integrator.start(model, dt, state);
    std::vector<double> swing;
    const int steps = static_cast<int>(std::lround(seconds / dt));
    for (int n = 0; n < steps; ++n) {
        integrator.step(model, dt, state);
        swing.push_back(turning_angle(state.position, 0) - model.rest_turning_rad);
    }
    return swing;
}

TEST(Bending, ARingVibratesInModeTwoAtTheDiscreteRingsFrequency) {
    for (const int particles : {16, 64}) {
        const Model model = testing::undamped_model(particles);
        const double expected = discrete_mode_frequency(
            particles, 2, model.particle_mass_kg, model.edge_length_m, model.k_bend);
        const double dt = 1e-5;
        const std::vector<double> swing = mode_two_swing(model, dt, 4 * 2 * kPi / expected);
        // Zero crossings, interpolated within the step: half a period apart.
        std::vector<double> crossings;
        for (std::size_t i = 1; i < swing.size(); ++i)
            if ((swing[i - 1] < 0) != (swing[i] < 0))
                crossings.push_back(dt * (i + swing[i - 1] / (swing[i - 1] - swing[i])));
        ASSERT_GE(crossings.size(), 6u);
        const double half_period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
        EXPECT_NEAR(kPi / half_period, expected, 1e-4 * expected) << "N = " << particles;
    }
    // The discrete ring is not the continuous one (omega_2^2 = 36/5 EI / (rho A R^4)): at N = 16
    // they differ by more than the tolerance above, so the formula matters.
    const Model coarse = testing::undamped_model(16);
    const double radius = 0.05, line_mass = coarse.total_mass() / coarse.circumference_m;
    const double continuous =
        std::sqrt(36.0 / 5 * coarse.constants.flexural_rigidity_Nm2 / (line_mass * std::pow(radius, 4)));
    const double discrete = discrete_mode_frequency(16, 2, coarse.particle_mass_kg,
                                                    coarse.edge_length_m, coarse.k_bend);
    EXPECT_GT(std::abs(discrete / continuous - 1), 1e-3);
    EXPECT_LT(std::abs(discrete / continuous - 1), 0.05);
}

TEST(Bending, TheDamperDecaysModeTwoAtItsRate) {
    // The damper has the spring's form (b theta' beside k theta), so mode n decays at
    // gamma = (b / k) omega_n^2 / 2: 3.9 /s for the paper's ring.
    const Model model = testing::paper_model(32);
    const double omega = discrete_mode_frequency(32, 2, model.particle_mass_kg,
                                                 model.edge_length_m, model.k_bend);
    const double expected = 0.5 * model.b_bend / model.k_bend * omega * omega;
    const std::vector<double> swing = mode_two_swing(model, 1e-5, 8 * kPi / omega);
    // The extremes of the swing, one every half period: ln |peak| against time.
    double st = 0, sy = 0, stt = 0, sty = 0;
    int peaks = 0;
    for (std::size_t i = 1; i + 1 < swing.size(); ++i)
        if (std::abs(swing[i]) > std::abs(swing[i - 1]) && std::abs(swing[i]) >= std::abs(swing[i + 1])) {
            const double t = 1e-5 * (i + 1), y = std::log(std::abs(swing[i]));
            st += t, sy += y, stt += t * t, sty += t * y, ++peaks;
        }
    ASSERT_GE(peaks, 6);
    const double rate = -(peaks * sty - st * sy) / (peaks * stt - st * st);
    EXPECT_NEAR(rate, expected, 0.02 * expected);
}

}  // namespace
}  // namespace ringjump
