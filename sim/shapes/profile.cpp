#include <ringjump/sim/shapes/profile.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <sstream>

#include <ringjump/sim/model/cyclic_band.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/model.hpp>

namespace ringjump {

const char* basis_name(CurvatureProfile::Basis basis) {
    switch (basis) {
        case CurvatureProfile::Basis::fourier: return "fourier";
        case CurvatureProfile::Basis::nodes: return "nodes";
        case CurvatureProfile::Basis::bumps: return "bumps";
        case CurvatureProfile::Basis::threads: return "threads";
    }
    return "?";
}

int CurvatureProfile::FlatRun::particles_at(int n) const {
    if (of_particles <= 0 || n == of_particles) return particles;
    const double scaled = static_cast<double>(particles) * n / of_particles;
    const int parity = particles % 2;
    return std::max(parity, 2 * static_cast<int>(std::lround((scaled - parity) / 2)) + parity);
}

int CurvatureProfile::parameter_count() const {
    switch (basis) {
        case Basis::fourier: return static_cast<int>(cosines.size() + sines.size());
        case Basis::nodes: return static_cast<int>(nodes.size());
        case Basis::bumps: return static_cast<int>(3 * bumps.size());
        case Basis::threads: return static_cast<int>(2 * threads.size());
    }
    return 0;
}

std::string CurvatureProfile::validate() const {
    std::ostringstream out;
    auto finite = [](const std::vector<double>& v) {
        for (double x : v)
            if (!std::isfinite(x)) return false;
        return true;
    };
    switch (basis) {
        case Basis::fourier:
            if (cosines.size() != sines.size())
                out << "fourier profile: " << cosines.size() << " cosines but " << sines.size()
                    << " sines (both run over modes 2..M)";
            else if (!finite(cosines) || !finite(sines))
                out << "fourier profile: non-finite coefficient";
            break;
        case Basis::nodes:
            if (nodes.size() < 4) out << "nodes profile: needs at least 4 nodes, has " << nodes.size();
            else if (!finite(nodes)) out << "nodes profile: non-finite node value";
            break;
        case Basis::bumps:
            for (std::size_t i = 0; i < bumps.size(); ++i)
                if (!(bumps[i].width > 0) || !std::isfinite(bumps[i].at) ||
                    !std::isfinite(bumps[i].height) || !std::isfinite(bumps[i].width))
                    out << "bump " << i << ": width must be positive and every value finite; ";
            break;
        case Basis::threads:
            out << validate_threads(threads);
            if (!flat_runs.empty()) out << "flat runs do not apply to a thread layout; ";
            break;
    }
    for (std::size_t i = 0; i < flat_runs.size(); ++i)
        if (flat_runs[i].particles < 2 || !std::isfinite(flat_runs[i].at))
            out << "flat run " << i << ": needs at least 2 particles; ";
    return out.str();
}

std::vector<double> CurvatureProfile::sample(int n) const {
    if (const std::string problem = validate(); !problem.empty()) throw InputError(problem);
    std::vector<double> f(n, 0.0);
    switch (basis) {
        case Basis::fourier:
            for (std::size_t k = 0; k < cosines.size(); ++k) {
                const double mode = 2.0 + static_cast<double>(k);
                for (int j = 0; j < n; ++j) {
                    const double angle = 2 * kPi * mode * j / n;
                    f[j] += cosines[k] * std::cos(angle) + sines[k] * std::sin(angle);
                }
            }
            break;
        case Basis::bumps:
            for (const Bump& b : bumps)
                for (int j = 0; j < n; ++j) {
                    const double d = std::sin(kPi * (static_cast<double>(j) / n - b.at)) / kPi;
                    f[j] += b.height * std::exp(-0.5 * d * d / (b.width * b.width));
                }
            break;
        case Basis::nodes: {
            // Periodic cubic spline through (u_k, y_k), spacing h = 1/K: the second derivatives
            // M_k solve M_{k-1} + 4 M_k + M_{k+1} = 6 (y_{k-1} - 2 y_k + y_{k+1}) / h^2.
            const int k_count = static_cast<int>(nodes.size());
            const double h = 1.0 / k_count;
            Eigen::VectorXd second(k_count);
            for (int k = 0; k < k_count; ++k)
                second(k) = 6.0 *
                            (nodes[(k + k_count - 1) % k_count] - 2 * nodes[k] +
                             nodes[(k + 1) % k_count]) /
                            (h * h);
            CyclicBandSolver solver;
            solver.resize(k_count, 1);
            for (int k = 0; k < k_count; ++k) {
                solver.set(k, k, 4.0);
                solver.set(k, (k + 1) % k_count, 1.0);
            }
            solver.factorize();
            solver.solve(second);
            for (int j = 0; j < n; ++j) {
                const double u = static_cast<double>(j) / n;
                const int k = std::min(static_cast<int>(u / h), k_count - 1);
                const int k1 = (k + 1) % k_count;
                const double t = (u - k * h) / h;  // in [0, 1)
                const double a = 1 - t, b = t;
                f[j] = a * nodes[k] + b * nodes[k1] +
                       ((a * a * a - a) * second(k) + (b * b * b - b) * second(k1)) * h * h / 6.0;
            }
            break;
        }
        case Basis::threads:
            throw InputError("a thread layout has no curvature profile: its shape is the "
                             "threads' equilibrium (threads.hpp)");
    }
    return f;
}

}  // namespace ringjump
