// Curvature profiles over arc length: the search space of shapes. A profile f(u), u = s / L in
// [0, 1) counterclockwise from the bottom, is the shape of the curvature perturbation; the
// shape builder (shapes.hpp) scales it and closes the ring.
#pragma once

#include <string>
#include <vector>

#include <ringjump/sim/shapes/threads.hpp>

namespace ringjump {

struct CurvatureProfile {
    enum class Basis {
        fourier,  // global: sum over n = 2..M of a_n cos(2 pi n u) + b_n sin(2 pi n u)
        nodes,    // local: values at u_k = k / K, joined by a periodic cubic spline
        bumps,    // local: sum of smooth periodic bumps h exp(-d^2 / (2 w^2)), d = sin(pi (u - c)) / pi
        threads,  // not a profile: the shape threads hold (threads.hpp), built by its equilibrium
    };
    struct Bump {
        double at = 0;      // centre, fraction of the circumference from the bottom
        double width = 0.1;  // standard width, same unit
        double height = 1;   // sign and relative size
    };
    // A run of particles held straight (zero curvature), centred at `at`: a ring pressed flat
    // against a plate, as the paper's dish rests on the ground.
    struct FlatRun {
        double at = 0;
        int particles = 0;  // number of particles whose turning angle is zero
        // The ring's N that `particles` counts for (a problem file's "particles"); 0: any N.
        // Built at another N the run keeps its share of the circumference, so a resampled shape
        // is the same shape: particles x N / of_particles, rounded to the same parity (a run
        // centred on a particle stays symmetric about it).
        int of_particles = 0;
        [[nodiscard]] int particles_at(int n) const;
    };

    Basis basis = Basis::fourier;
    std::vector<double> cosines;  // fourier: a_2 .. a_M
    std::vector<double> sines;    // fourier: b_2 .. b_M
    std::vector<double> nodes;    // nodes: K >= 4 values
    std::vector<Bump> bumps;
    std::vector<ThreadTie> threads;  // threads: 2 to 6 ties
    std::vector<FlatRun> flat_runs;

    // Number of free parameters of the basis (what an optimiser varies).
    [[nodiscard]] int parameter_count() const;
    // f at each of n equally spaced points u_j = j / n. Throws InputError for an empty or
    // malformed profile.
    [[nodiscard]] std::vector<double> sample(int n) const;
    // Empty when usable; otherwise what is wrong.
    [[nodiscard]] std::string validate() const;
};

const char* basis_name(CurvatureProfile::Basis basis);

}  // namespace ringjump
