#include "threads.hpp"

#include "bending.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include <omp.h>

#include "errors.hpp"
#include "geometry.hpp"
#include "limits.hpp"
#include "shapes.hpp"

namespace ringjump {

std::string validate_threads(const std::vector<ThreadTie>& ties) {
    std::ostringstream out;
    const int k = static_cast<int>(ties.size());
    if (k < kMinThreads || k > kMaxThreads) {
        out << "a thread layout needs " << kMinThreads << " to " << kMaxThreads << " threads, has "
            << k;
        return out.str();
    }
    for (int i = 0; i < k; ++i) {
        if (!(ties[i].at >= 0 && ties[i].at < 1))
            out << "thread " << i << ": at = " << ties[i].at << " must be in [0, 1); ";
        if (!(ties[i].length_ratio > 0 && std::isfinite(ties[i].length_ratio)))
            out << "thread " << i << ": length_ratio = " << ties[i].length_ratio
                << " must be positive; ";
        for (int j = 0; j < i; ++j) {
            const double d = std::abs(ties[i].at - ties[j].at);
            if (std::min(d, 1 - d) < 1e-9)
                out << "threads " << j << " and " << i << " are tied at the same point; ";
        }
    }
    return out.str();
}

ThreadAttachment thread_attachment(double at, int particles) {
    const double position = at * particles;
    ThreadAttachment a;
    a.edge = wrap(static_cast<int>(std::floor(position)), particles);
    a.fraction = position - std::floor(position);
    a.particle = wrap(static_cast<int>(std::lround(position)), particles);
    return a;
}

Eigen::Vector2d tie_point(const Points& x, const ThreadAttachment& a) {
    const int n = static_cast<int>(x.cols());
    return (1 - a.fraction) * x.col(a.edge) + a.fraction * x.col(wrap(a.edge + 1, n));
}

namespace {

// Residuals whose half squares are the energies (Ceres minimises 1/2 sum r^2).

// sqrt(k) theta_j: 1/2 k theta^2, the simulator's turning angle at the middle particle.
struct BendingResidual {
    double sqrt_k, rest;
    template <typename T>
    bool operator()(const T* a, const T* b, const T* c, T* r) const {
        const T ax = b[0] - a[0], ay = b[1] - a[1], bx = c[0] - b[0], by = c[1] - b[1];
        r[0] = sqrt_k * (atan2(ax * by - ay * bx, ax * bx + ay * by) - rest);
        return true;
    }
};

// Augmented Lagrangian term of an equality |e| = l: 1/2 rho (g + lambda / rho)^2.
struct EdgeResidual {
    double sqrt_rho, length;
    const double* shift;  // lambda / rho, updated between solves
    template <typename T>
    bool operator()(const T* a, const T* b, T* r) const {
        const T dx = b[0] - a[0], dy = b[1] - a[1];
        r[0] = sqrt_rho * (sqrt(dx * dx + dy * dy) - length + *shift);
        return true;
    }
};

// The ground spring 1/2 k_g d^2 (d the penetration) and gravity m g y, the latter as
// 1/2 (sqrt(2 m g (y + C)))^2 (y + C > 0 for any ring on the ground): the same gradient, exactly.
struct GroundGravityResidual {
    double sqrt_k_ground, two_weight;
    // C sets the Gauss-Newton curvature W / 2C of the linear potential; near the ring's size it
    // is near the true curvature of rolling on the ground, which is what lets a ring roll to rest.
    static constexpr double kOffset_m = 0.05;
    template <typename T>
    bool operator()(const T* p, T* r) const {
        r[0] = p[1] < T(0) ? T(-sqrt_k_ground) * p[1] : T(0);
        r[1] = sqrt(two_weight * (p[1] + T(kOffset_m)));
        return true;
    }
};

// Augmented Lagrangian term of an inequality |tie - knot| <= L: 1/2 rho max(0, g + mu / rho)^2,
// g = |d| - L, d = tie - knot. Gauss-Newton's J^T J would miss the taut thread's geometric
// stiffness across itself, rho g+ / |d| (its tension over its length): two nearly straight
// threads would leave the knot with none, and Levenberg-Marquardt crawls. A second residual,
// always zero, carries it in its Jacobian, so J^T J is the term's exact Hessian.
class ThreadCost final : public ceres::SizedCostFunction<2, 2, 2, 2> {
public:
    ThreadCost(double sqrt_rho, double length, double fraction, const double* shift)
        : sqrt_rho_(sqrt_rho), length_(length), fraction_(fraction), shift_(shift) {}
    bool Evaluate(double const* const* p, double* r, double** jacobians) const override {
        const double* a = p[0];
        const double* b = p[1];
        const double* knot = p[2];
        const Eigen::Vector2d d((1 - fraction_) * a[0] + fraction_ * b[0] - knot[0],
                                (1 - fraction_) * a[1] + fraction_ * b[1] - knot[1]);
        const double distance = std::max(d.norm(), 1e-15);
        const double g = distance - length_ + *shift_;
        const bool taut = g > 0;
        r[0] = taut ? sqrt_rho_ * g : 0.0;
        r[1] = 0.0;
        if (!jacobians) return true;
        const Eigen::Vector2d along = d / distance, across(-along.y(), along.x());
        const double bend = taut ? sqrt_rho_ * std::sqrt(g / distance) : 0.0;
        const Eigen::Vector2d row0 = taut ? Eigen::Vector2d(sqrt_rho_ * along) : Eigen::Vector2d::Zero();
        const Eigen::Vector2d row1 = bend * across;
        const double factor[3] = {1 - fraction_, fraction_, -1.0};  // d(d)/d(block)
        for (int block = 0; block < 3; ++block) {
            if (!jacobians[block]) continue;
            double* jac = jacobians[block];  // row-major 2 x 2
            jac[0] = factor[block] * row0.x();
            jac[1] = factor[block] * row0.y();
            jac[2] = factor[block] * row1.x();
            jac[3] = factor[block] * row1.y();
        }
        return true;
    }

private:
    double sqrt_rho_, length_, fraction_;
    const double* shift_;
};

// A proximal pull of the knot toward where the last round left it, 1/2 w |knot - anchor|^2.
// Gauss-Newton sees no stiffness of the knot across its threads (their tension's geometric
// stiffness T / d is second order in the residuals), and two nearly straight threads leave it
// none at all; this supplies it. At convergence the knot stops moving, and the pull vanishes.
struct KnotResidual {
    const double* sqrt_weight;
    const double* anchor;
    template <typename T>
    bool operator()(const T* knot, T* r) const {
        r[0] = *sqrt_weight * (knot[0] - anchor[0]);
        r[1] = *sqrt_weight * (knot[1] - anchor[1]);
        return true;
    }
};

// Rolls the ring (with its knot) as a rigid body to rest: while its centre of gravity is not
// above its support, it turns about its lowest hull particle onto the next hull edge on the
// side of the centre of gravity. Gauss-Newton cannot see that rolling lowers the potential
// (the curvature of a rolling ring's potential can be negative), so it is done here, exactly;
// the internal equilibrium does not change under a rigid motion.
void roll_to_rest(std::vector<double>& flat, double* knot, const Eigen::VectorXd* masses) {
    const int n = static_cast<int>(flat.size() / 2);
    Eigen::Map<Points> x(flat.data(), 2, n);
    for (int turn = 0; turn < n; ++turn) {
        const std::vector<int> hull = convex_hull_indices(x);
        const int h = static_cast<int>(hull.size());
        int low = 0;
        for (int i = 1; i < h; ++i)
            if (x(1, hull[i]) < x(1, hull[low])) low = i;
        const double centre = masses ? centre_of_gravity(x, masses).x() : x.row(0).mean();
        const Eigen::Vector2d pivot = x.col(hull[low]);
        const Eigen::Vector2d right = x.col(hull[(low + 1) % h]), left = x.col(hull[(low + h - 1) % h]);
        const double tolerance = 1e-9;  // metres of centre-of-gravity offset worth a roll
        Eigen::Vector2d along;
        if (centre > pivot.x() + tolerance && centre > right.x()) along = right - pivot;
        else if (centre < pivot.x() - tolerance && centre < left.x()) along = pivot - left;
        else if (centre > pivot.x() + tolerance && right.y() > pivot.y() + 1e-12) along = right - pivot;
        else if (centre < pivot.x() - tolerance && left.y() > pivot.y() + 1e-12) along = pivot - left;
        else return;  // above its support
        const double angle = -std::atan2(along.y(), along.x());
        Eigen::Matrix2d r;
        r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
        for (int j = 0; j < n; ++j) x.col(j) = pivot + r * (x.col(j) - pivot);
        const Eigen::Vector2d k = pivot + r * (Eigen::Vector2d(knot[0], knot[1]) - pivot);
        knot[0] = k.x();
        knot[1] = k.y();
    }
}

double thread_distance(const Points& x, const ThreadAttachment& a, const Eigen::Vector2d& knot) {
    return (tie_point(x, a) - knot).norm();
}

// The circle of the model, particle 0 at the bottom on the ground, the knot at its centre.
ThreadHold circle_start(const Model& model, const std::vector<ThreadTie>& ties) {
    ThreadHold h;
    h.position = ring_from_bending_angles(model, Eigen::VectorXd::Zero(model.particles));
    h.position.row(1).array() -= h.position.row(1).minCoeff();
    h.knot_m = h.position.rowwise().mean();
    h.edge_tension_N = Eigen::VectorXd::Zero(model.particles);
    h.threads.resize(ties.size());
    for (std::size_t k = 0; k < ties.size(); ++k) {
        h.threads[k].at = ties[k].at;
        h.threads[k].attachment = thread_attachment(ties[k].at, model.particles);
    }
    return h;
}

}  // namespace

namespace {

// The equilibrium with gravity and the ground (`resting`), or of the ring alone, free in space
// (its rigid motions held by particle 0 and the height of particle 1), where there is no rolling
// for the solver to crawl through: the continuation in the lengths runs on that.
ThreadHold solve_equilibrium(const Model& model, const std::vector<ThreadTie>& ties,
                             const std::vector<double>& lengths_m, const ThreadHold* start,
                             bool resting, double tolerance_m) {
    if (const std::string problem = validate_threads(ties); !problem.empty()) throw InputError(problem);
    const int n = model.particles;
    const int count = static_cast<int>(ties.size());
    if (static_cast<int>(lengths_m.size()) != count) throw InputError("one length per thread");
    ThreadHold hold = start ? *start : circle_start(model, ties);
    if (hold.position.cols() != n || static_cast<int>(hold.threads.size()) != count)
        hold = circle_start(model, ties);
    hold.solves = 0;
    for (int k = 0; k < count; ++k) {
        hold.threads[k].at = ties[k].at;
        hold.threads[k].attachment = thread_attachment(ties[k].at, n);
        hold.threads[k].length_m = lengths_m[k];
    }

    // Penalties stiff against the bending (k / l^2) so the multipliers converge fast; they set
    // the conditioning, not the answer.
    const double l = model.edge_length_m;
    const double rho = 1e3 * model.k_bend / (l * l);
    const double sqrt_rho = std::sqrt(rho);
    std::vector<double> x(2 * n), knot = {hold.knot_m.x(), hold.knot_m.y()};
    for (int j = 0; j < n; ++j) {
        x[2 * j] = hold.position(0, j);
        x[2 * j + 1] = hold.position(1, j);
    }
    std::vector<double> edge_shift(n), thread_shift(count);
    for (int j = 0; j < n; ++j) edge_shift[j] = hold.edge_tension_N(j) / rho;
    for (int k = 0; k < count; ++k) thread_shift[k] = hold.threads[k].tension_N / rho;

    ceres::Problem problem;
    auto at = [&](int j) { return &x[2 * wrap(j, n)]; };
    for (int j = 0; j < n; ++j) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<BendingResidual, 1, 2, 2, 2>(
                new BendingResidual{std::sqrt(model.joint_k_bend(j)), model.rest_turning_rad}),
            nullptr, at(j - 1), at(j), at(j + 1));
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeResidual, 1, 2, 2>(
                                     new EdgeResidual{sqrt_rho, l, &edge_shift[j]}),
                                 nullptr, at(j), at(j + 1));
        if (resting)
            problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<GroundGravityResidual, 2, 2>(new GroundGravityResidual{
                std::sqrt(model.k_ground), 2 * model.mass_kg(j) * model.constants.gravity_m_per_s2}),
            nullptr, at(j));
    }
    for (int k = 0; k < count; ++k) {
        const ThreadAttachment& a = hold.threads[k].attachment;
        problem.AddResidualBlock(
            new ThreadCost(sqrt_rho, lengths_m[k], a.fraction, &thread_shift[k]), nullptr,
            at(a.edge), at(a.edge + 1), knot.data());
    }

    double knot_anchor[2] = {knot[0], knot[1]};
    double knot_sqrt_weight = 1.0;
    auto set_knot_weight = [&] {
        double stiffness = 0;  // sum of T / d across the threads
        for (int k = 0; k < count; ++k)
            stiffness += rho * thread_shift[k] / std::max(lengths_m[k], 1e-6);
        // Not on the ground: there the pull would hold back the ring's rolling, which has next
        // to no stiffness, and the threads' exact Hessian (ThreadCost) holds the knot anyway.
        knot_sqrt_weight = resting ? 0.0 : std::sqrt(std::max(0.05 * stiffness, 1.0));
    };
    set_knot_weight();
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnotResidual, 2, 2>(
                                 new KnotResidual{&knot_sqrt_weight, knot_anchor}),
                             nullptr, knot.data());

    // Free in space, particle 0 and the height of particle 1 are held (the rigid motions).
    // On the ground nothing is held: a held coordinate would carry the sum of what every other
    // leaves unbalanced, unseen by the solver's gradient; Levenberg-Marquardt's damping copes
    // with the free horizontal shift.
    if (!resting) {
        problem.SetParameterBlockConstant(at(0));
        problem.SetManifold(at(1), new ceres::SubsetManifold(2, {1}));
    }

    ceres::Solver::Options options;
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    options.max_num_iterations = resting ? 300 : 100;  // on the ground it may have to roll
    options.function_tolerance = 1e-16;
    options.parameter_tolerance = 1e-16;
    options.gradient_tolerance = 1e-13;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;

    auto current = [&] {
        Points p(2, n);
        for (int j = 0; j < n; ++j) p.col(j) = Eigen::Vector2d(x[2 * j], x[2 * j + 1]);
        return p;
    };
    // Augmented Lagrangian rounds: each a Ceres solve, then the multipliers updated, until the
    // edges and taut threads hold their lengths to tolerance_m; a start too far from an
    // equilibrium (the inner solve stalls and the errors stop shrinking) fails fast, so the
    // caller can take a smaller step.
    bool converged = false;
    double edge_error = 0, thread_error = 0;
    double previous_error = std::numeric_limits<double>::infinity();
    int stalled = 0;
    double knot_move = 0;
    for (int round = 0; round < 80 && !converged && stalled < (resting ? 4 : 2); ++round) {
        if (resting) roll_to_rest(x, knot.data(), model.unequal_masses());
        knot_anchor[0] = knot[0];
        knot_anchor[1] = knot[1];
        ceres::Solver::Summary summary;
        ceres::Solve(options, &problem, &summary);
        ++hold.solves;
        if (!summary.IsSolutionUsable()) break;
        const Points p = current();
        const Eigen::Vector2d kn(knot[0], knot[1]);
        edge_error = 0;
        for (int j = 0; j < n; ++j) {
            const double g = edge(p, j).norm() - l;
            edge_error = std::max(edge_error, std::abs(g));
            edge_shift[j] += g;  // lambda += rho g
        }
        thread_error = 0;
        for (int k = 0; k < count; ++k) {
            const double g = thread_distance(p, hold.threads[k].attachment, kn) - lengths_m[k];
            const double next = std::max(0.0, thread_shift[k] + g);
            // Taut: the length is an equality; slack: the multiplier must have reached zero.
            thread_error = std::max(thread_error, next > 0 ? std::abs(g) : std::max(g, 0.0));
            if (next == 0 && thread_shift[k] > 0) thread_error = std::max(thread_error, tolerance_m * 2);
            thread_shift[k] = next;
        }
        // The proximal pull's force on the knot: it must vanish (below 1e-10 N) at the answer.
        knot_move = knot_sqrt_weight * knot_sqrt_weight *
                    std::hypot(knot[0] - knot_anchor[0], knot[1] - knot_anchor[1]);
        knot_anchor[0] = knot[0];
        knot_anchor[1] = knot[1];
        set_knot_weight();
        // On the ground, forces balanced to 1e-8 N (2e-7 of the weight): Ceres may stop on a tiny
        // change of cost along the ring's nearly free rolling before that.
        const double unbalanced = summary.iterations.empty()
                                      ? 0.0 : summary.iterations.back().gradient_max_norm;
        converged = edge_error < tolerance_m && thread_error < tolerance_m &&
                    knot_move < 1e-10 && (!resting || unbalanced < 1e-8) &&
                    summary.termination_type == ceres::CONVERGENCE;
        const double error = std::max({edge_error, thread_error, 1e-2 * knot_move});
        stalled = summary.termination_type != ceres::CONVERGENCE && error > 0.3 * previous_error
                      ? stalled + 1 : 0;
        previous_error = error;
    }
    if (!converged) {
        std::ostringstream out;
        out << "no equilibrium of the ring with its threads found (edges off by " << edge_error
            << " m, threads by " << thread_error << " m, the knot pulled by " << knot_move
            << " N after " << hold.solves << " solves)";
        throw InputError(out.str());
    }
    hold.position = current();
    hold.knot_m = Eigen::Vector2d(knot[0], knot[1]);
    hold.edge_tension_N.resize(n);
    for (int j = 0; j < n; ++j) hold.edge_tension_N(j) = rho * edge_shift[j];
    hold.max_edge_error_m = edge_error;
    for (int k = 0; k < count; ++k) {
        HeldThread& t = hold.threads[k];
        t.tension_N = rho * thread_shift[k];
        t.distance_m = thread_distance(hold.position, t.attachment, hold.knot_m);
        t.slack = t.tension_N == 0;
    }
    hold.bending_energy_J = bending_energy(model, hold.position);
    return hold;
}

}  // namespace

ThreadHold solve_thread_equilibrium(const Model& model, const std::vector<ThreadTie>& ties,
                                    const std::vector<double>& lengths_m, const ThreadHold* start) {
    return solve_equilibrium(model, ties, lengths_m, start, true, 1e-12);
}

ThreadHold hold_at_energy(const Model& model, const std::vector<ThreadTie>& ties,
                          double stored_energy_J) {
    if (const std::string problem = validate_threads(ties); !problem.empty()) throw InputError(problem);
    if (!(stored_energy_J > 0) || !std::isfinite(stored_energy_J))
        throw InputError("stored energy " + std::to_string(stored_energy_J) + " J must be positive");
    const int count = static_cast<int>(ties.size());
    const double radius = 0.5 * model.constants.diameter_m;
    ThreadHold circle = circle_start(model, ties);
    // The smallest factor at which the circle, knot at its centre, holds every thread taut or
    // slack: the shortest thread just taut.
    double s_start = 0;
    for (int k = 0; k < count; ++k)
        s_start = std::max(s_start, thread_distance(circle.position, circle.threads[k].attachment,
                                                    circle.knot_m) /
                                        (ties[k].length_ratio * radius));
    auto lengths = [&](double s) {
        std::vector<double> out(count);
        for (int k = 0; k < count; ++k) out[k] = s * ties[k].length_ratio * radius;
        return out;
    };
    int solves = 0;
    // q = sqrt(E / E*) grows about linearly as the threads shorten: the root is q = 1.
    auto q_of = [&](const ThreadHold& h) { return std::sqrt(h.bending_energy_J / stored_energy_J); };
    auto cannot = [&](const std::string& why) {
        std::ostringstream out;
        out << "the threads cannot hold the ring at " << stored_energy_J << " J: " << why;
        return InputError(out.str());
    };

    // Continuation: shorten in steps sized to raise q by about 0.2, each solve from the last.
    ThreadHold low = circle;  // q < 1 side
    double s_low = s_start, q_low = 0;
    ThreadHold high;
    double s_high = 0, q_high = 0;
    double ds = 0.03 * s_start;
    bool bracketed = false;
    for (int step = 0; step < 200 && !bracketed; ++step) {
        const double s = s_low - ds;
        if (s <= 1e-3 * s_start) throw cannot("shortened to nothing they store only " +
                                              std::to_string(low.bending_energy_J) + " J");
        ThreadHold trial;
        try {
            trial = solve_equilibrium(model, ties, lengths(s), &low, false, 1e-10);
            trial.length_factor = s;
        } catch (const InputError&) {
            ds *= 0.5;
            if (ds < 1e-9 * s_start) throw cannot("no equilibrium as the threads shorten");
            continue;
        }
        solves += trial.solves;
        const double q = q_of(trial);
        if (q >= 1) {
            high = trial;
            s_high = s;
            q_high = q;
            bracketed = true;
            break;
        }
        const double slope = (q - q_low) / ds;
        if (q - q_low > 0.25 && ds > 1e-6 * s_start) {  // too big a step: the path may jump branches
            ds *= 0.5;
            continue;
        }
        low = trial;
        s_low = s;
        q_low = q;
        const double want = std::min(0.15, 1.0 - q + 0.02);
        ds = slope > 0 ? std::clamp(want / slope, 0.5 * ds, 2 * ds) : 2 * ds;
    }
    if (!bracketed) throw cannot("shortening the threads does not store it");

    // Bracketed secant (Illinois) on q(s) - 1, each solve from the nearer end.
    ThreadHold best = high;
    double f_low = q_low - 1, f_high = q_high - 1;
    int side = 0;
    for (int iteration = 0; iteration < 60; ++iteration) {
        if (std::abs(best.bending_energy_J / stored_energy_J - 1) < 1e-7) break;
        double s = s_high - f_high * (s_high - s_low) / (f_high - f_low);
        if (!(s > s_high && s < s_low)) s = 0.5 * (s_low + s_high);
        if (s_low - s_high < 1e-14 * s_start)
            throw cannot("the equilibrium snaps through it (the energy jumps from " +
                         std::to_string(low.bending_energy_J) + " to " +
                         std::to_string(high.bending_energy_J) + " J)");
        const ThreadHold& from = std::abs(f_low) < std::abs(f_high) ? low : high;
        ThreadHold trial = solve_equilibrium(model, ties, lengths(s), &from, false, 1e-10);
        trial.length_factor = s;
        solves += trial.solves;
        const double f = q_of(trial) - 1;
        if (f >= 0) {
            high = trial;
            s_high = s;
            f_high = f;
            if (side == 1) f_low *= 0.5;
            side = 1;
        } else {
            low = trial;
            s_low = s;
            f_low = f;
            if (side == -1) f_high *= 0.5;
            side = -1;
        }
        best = std::abs(f_low) < std::abs(f_high) ? low : high;
    }
    if (!(std::abs(best.bending_energy_J / stored_energy_J - 1) < 1e-7))
        throw cannot("the energy root did not converge");

    // Then on the ground: rested in the orientation it rolls to, gravity and the ground added,
    // and the factor corrected by secant steps (the weight changes the energy by little).
    {
        std::vector<double> flat(best.position.data(), best.position.data() + best.position.size());
        double knot[2] = {best.knot_m.x(), best.knot_m.y()};
        Eigen::Map<Points> x(flat.data(), 2, model.particles);
        const double lowest = x.row(1).minCoeff();
        x.row(1).array() -= lowest;
        knot[1] -= lowest;
        roll_to_rest(flat, knot, model.unequal_masses());
        const double lowest_after = x.row(1).minCoeff();
        x.row(1).array() -= lowest_after;
        knot[1] -= lowest_after;
        best.position = x;
        best.knot_m = Eigen::Vector2d(knot[0], knot[1]);
    }
    double slope = (q_high - q_low) / (s_high - s_low);  // dq/ds, negative
    if (!(slope < 0)) slope = -1.0 / s_start;
    double s = best.length_factor;
    ThreadHold resting;
    double previous_s = 0, previous_q = 0;
    for (int iteration = 0; iteration < 12; ++iteration) {
        try {
            resting = solve_equilibrium(model, ties, lengths(s), &best, true, 1e-12);
        } catch (const InputError& e) {
            throw cannot(std::string("on the ground: ") + e.what());
        }
        resting.length_factor = s;
        solves += resting.solves;
        const double q = q_of(resting);
        if (std::abs(resting.bending_energy_J / stored_energy_J - 1) < 1e-10) break;
        if (iteration > 0 && q != previous_q) slope = (q - previous_q) / (s - previous_s);
        previous_s = s;
        previous_q = q;
        best = resting;
        s -= (q - 1) / slope;
    }
    if (!(std::abs(resting.bending_energy_J / stored_energy_J - 1) < 1e-10))
        throw cannot("the energy root on the ground did not converge");
    resting.solves = solves;
    return resting;
}

namespace {

// A hold's slack threads (hold_problems' first half), appended to `out`.
void add_slack_problems(const ThreadHold& hold, std::ostringstream& out, double& violation_m) {
    for (std::size_t k = 0; k < hold.threads.size(); ++k) {
        const HeldThread& t = hold.threads[k];
        const double slack = t.length_m - t.distance_m;
        if (t.slack && slack > 1e-7) {
            out << (out.tellp() > 0 ? "; " : "") << "thread " << k << " (at " << t.at
                << ") is slack by " << slack * 1e3
                << " mm: to hold it at its length it would have to push, and a thread only "
                   "pulls (shorten it or drop it)";
            violation_m = std::max(violation_m, slack);
        }
    }
}

// What no length of the threads mends (hold_problems' second half), appended to `out`: the
// knot outside the ring, a thread across the strip.
void add_geometry_problems(const ThreadHold& hold, std::ostringstream& out, double& violation_m) {
    const Points& x = hold.position;
    const int n = static_cast<int>(x.cols());
    // The knot inside the ring (winding number), and no thread crossing the strip.
    double winding = 0;
    for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d a = x.col(j) - hold.knot_m, b = x.col(wrap(j + 1, n)) - hold.knot_m;
        winding += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    }
    if (std::abs(winding) < kPi) {
        out << (out.tellp() > 0 ? "; " : "") << "the knot lies outside the ring";
        violation_m = std::max(violation_m, 1e-3);
    }
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
        return u.x() * v.y() - u.y() * v.x();
    };
    for (std::size_t k = 0; k < hold.threads.size(); ++k) {
        const ThreadAttachment& a = hold.threads[k].attachment;
        const Eigen::Vector2d p = tie_point(x, a), q = hold.knot_m;
        for (int j = 0; j < n; ++j) {
            if (j == a.edge || j == wrap(a.edge - 1, n) || j == wrap(a.edge + 1, n)) continue;
            const Eigen::Vector2d c = x.col(j), d = x.col(wrap(j + 1, n));
            const double d1 = cross(q - p, c - p), d2 = cross(q - p, d - p);
            const double d3 = cross(d - c, p - c), d4 = cross(d - c, q - c);
            if (d1 * d2 < 0 && d3 * d4 < 0) {
                out << (out.tellp() > 0 ? "; " : "") << "thread " << k << " (at "
                    << hold.threads[k].at << ") crosses the strip at edge " << j;
                violation_m = std::max(violation_m, 1e-3);
                break;
            }
        }
    }
}

}  // namespace

std::string hold_problems(const ThreadHold& hold, double& violation_m) {
    std::ostringstream out;
    violation_m = 0;
    add_slack_problems(hold, out, violation_m);
    add_geometry_problems(hold, out, violation_m);
    return out.str();
}

void place_hold_on_ground(ThreadHold& hold) {
    const Eigen::Vector2d shift(-hold.position.row(0).mean(), -hold.position.row(1).minCoeff());
    hold.position.colwise() += shift;
    hold.knot_m += shift;
}

namespace {

// Layout from the fit's parameters: K arc positions (wrapped into [0, 1)), then ln(r_k / r_0).
std::vector<ThreadTie> layout_of(const double* p, int count) {
    std::vector<ThreadTie> ties(count);
    for (int k = 0; k < count; ++k) {
        ties[k].at = p[k] - std::floor(p[k]);
        ties[k].length_ratio = k == 0 ? 1.0 : std::exp(p[count + k - 1]);
    }
    return ties;
}

// A slack thread's residual per metre of slack, against the particles' (whose squares sum to
// the mean squared distance): 10 makes 0.1 mm of slack cost as much as 1 mm of RMS distance,
// so the fit pulls a slack thread taut long before it trades shape for it.
constexpr double kSlackWeight = 10;
// A particle's surface strain above 0.99 of the yield strain costs kStrainWeight times the
// excess (over sqrt N, as the offsets): 100 m makes an excess of 1e-4 (1.5 % of the yield) at one
// particle cost as much as 1.25 mm of RMS distance, so the fit stays within the elastic limit a
// valid shape needs, with a 1 % margin for the soft penalty's last small excess.
constexpr double kStrainWeight = 100;
constexpr double kStrainFraction = 0.99;
// The finite-difference step in the arc positions and ln ratios (both of order one): the
// equilibria are solved to 1e-12 m and 1e-10 of the energy, so the differences' noise is some
// 1e-7 of the Jacobian's entries; their truncation error, of the step's order, only slows
// Gauss-Newton's last steps (the residual's zero is unchanged).
constexpr double kDifferenceStep = 1e-5;

// The fit's residuals at a trial layout: each particle's offset from the target, scaled by
// 1 / sqrt(N) (their squares sum to the mean squared distance), then each thread's slack times
// kSlackWeight, then each particle's surface strain beyond the limit (kStrainWeight). A layout
// that cannot be built (no equilibrium at the energy, a thread across the strip, the knot
// outside) gives no residuals: Ceres then rejects the step and shrinks its trust
// region, and a finite difference that lands there is taken from the other side.
class FitCost final : public ceres::CostFunction {
public:
    FitCost(const Model& model, const Points& target, double energy_J, int count, ThreadFit& fit)
        : model_(model), target_(target), energy_J_(energy_J), count_(count), fit_(fit) {
        set_num_residuals(3 * model.particles + count);
        mutable_parameter_block_sizes()->push_back(2 * count - 1);
    }

    // The residuals at p, or why the layout there cannot be built (empty when it can).
    std::string residuals_at(const std::vector<double>& p, double* r) const {
        if (p == cached_p_) {
            std::copy(cached_r_.begin(), cached_r_.end(), r);
            return cached_error_;
        }
        cached_p_ = p;
        cached_r_.assign(num_residuals(), 0.0);
        cached_error_ = evaluate(p, cached_r_.data());
        std::copy(cached_r_.begin(), cached_r_.end(), r);
        return cached_error_;
    }

    bool Evaluate(double const* const* parameters, double* residuals,
                  double** jacobians) const override {
        const int m = 2 * count_ - 1, rows = num_residuals();
        std::vector<double> p(parameters[0], parameters[0] + m);
        if (!residuals_at(p, residuals).empty()) return false;
        if (!jacobians || !jacobians[0]) return true;
        // Forward differences (each costs a whole equilibrium, so one a parameter, not two),
        // backward where forward cannot be built, a zero column where neither can
        // (Levenberg-Marquardt's damping then keeps that parameter still).
        std::vector<double> moved(rows);
        for (int i = 0; i < m; ++i) {
            std::vector<double> q = p;
            double step = kDifferenceStep;
            q[i] = p[i] + step;
            bool ok = residuals_at(q, moved.data()).empty();
            if (!ok) {
                step = -kDifferenceStep;
                q[i] = p[i] + step;
                ok = residuals_at(q, moved.data()).empty();
            }
            for (int row = 0; row < rows; ++row)
                jacobians[0][row * m + i] = ok ? (moved[row] - residuals[row]) / step : 0.0;
        }
        return true;
    }

private:
    std::string evaluate(const std::vector<double>& p, double* r) const {
        ++fit_.evaluations;
        ThreadHold hold;
        try {
            hold = hold_at_energy(model_, layout_of(p.data(), count_), energy_J_);
        } catch (const InputError& e) {
            ++fit_.failed_evaluations;
            return e.what();
        }
        std::ostringstream problems;
        double violation = 0;
        add_geometry_problems(hold, problems, violation);
        if (problems.tellp() > 0) {
            ++fit_.failed_evaluations;
            return problems.str();
        }
        place_hold_on_ground(hold);
        const int n = model_.particles;
        const double scale = 1.0 / std::sqrt(static_cast<double>(n));
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < 2; ++i) r[2 * j + i] = scale * (hold.position(i, j) - target_(i, j));
        for (int k = 0; k < count_; ++k) {
            const HeldThread& t = hold.threads[k];
            r[2 * n + k] = t.slack ? kSlackWeight * std::max(0.0, t.length_m - t.distance_m) : 0.0;
        }
        // The surface strain as a valid shape reckons it (shapes.cpp): |turning| / l * t / 2.
        const Eigen::VectorXd turning = turning_angles(hold.position);
        const double limit = kStrainFraction * model_.constants.yield_strain;
        for (int j = 0; j < n; ++j) {
            const double strain =
                std::abs(turning(j)) / model_.edge_length_m * 0.5 * model_.constants.strip_thickness_m;
            r[2 * n + count_ + j] = scale * kStrainWeight * std::max(0.0, strain - limit);
        }
        return {};
    }

    const Model& model_;
    const Points& target_;
    double energy_J_;
    int count_;
    ThreadFit& fit_;
    // The last evaluation: Ceres asks for the residuals at an accepted step, then again with
    // the Jacobian there.
    mutable std::vector<double> cached_p_, cached_r_;
    mutable std::string cached_error_;
};

// The hold of `ties` with every slack thread shortened to just taut (1e-6 of its length under
// the distance it spans, some 20 nm: the shape moves by about as much), so a fit that ends
// barely slack gives a layout that can be built; the hold as it was when that fails.
ThreadHold tightened(const Model& model, std::vector<ThreadTie>& ties, double energy_J, ThreadHold hold) {
    std::vector<ThreadTie> shorter = ties;
    bool any = false;
    for (std::size_t k = 0; k < ties.size(); ++k) {
        const HeldThread& t = hold.threads[k];
        if (!t.slack || !(t.length_m > t.distance_m)) continue;
        shorter[k].length_ratio *= t.distance_m / t.length_m * (1 - 1e-6);
        any = true;
    }
    if (!any) return hold;
    try {
        ThreadHold taut = hold_at_energy(model, shorter, energy_J);
        ties = shorter;
        return taut;
    } catch (const InputError&) {
        return hold;
    }
}

}  // namespace

ThreadFit fit_threads(const Model& model, const Points& target, double stored_energy_J,
                      const std::vector<ThreadTie>& start, int max_iterations) {
    if (const std::string problem = validate_threads(start); !problem.empty()) throw InputError(problem);
    if (target.cols() != model.particles) throw InputError("the target shape has another particle count");
    if (max_iterations < 0) throw InputError("fit_threads: the iterations must not be negative");
    const int count = static_cast<int>(start.size());
    Points placed = target;
    placed.row(0).array() -= placed.row(0).mean();
    placed.row(1).array() -= placed.row(1).minCoeff();
    std::vector<double> p(2 * count - 1);
    for (int k = 0; k < count; ++k) p[k] = start[k].at;
    for (int k = 1; k < count; ++k) p[count + k - 1] = std::log(start[k].length_ratio / start[0].length_ratio);
    ThreadFit fit;
    auto* cost = new FitCost(model, placed, stored_energy_J, count, fit);
    {
        std::vector<double> r(cost->num_residuals());
        if (const std::string why = cost->residuals_at(p, r.data()); !why.empty()) {
            delete cost;
            throw InputError("the start layout cannot be held: " + why);
        }
    }
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, p.data());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = max_iterations;
    options.function_tolerance = 1e-10;
    options.parameter_tolerance = 1e-8;
    // A rejected step is cheap next to giving up: near the edge of what can be held several
    // in a row may fail before the trust region is small enough (Ceres' default stops at 5).
    options.max_num_consecutive_invalid_steps = 30;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    fit.iterations = static_cast<int>(summary.iterations.size()) - 1;  // iteration 0 is the start
    fit.termination = summary.message;
    fit.ties = layout_of(p.data(), count);
    ThreadHold hold = hold_at_energy(model, fit.ties, stored_energy_J);
    fit.hold = tightened(model, fit.ties, stored_energy_J, std::move(hold));
    place_hold_on_ground(fit.hold);
    fit.rms_m = std::sqrt((fit.hold.position - placed).colwise().squaredNorm().mean());
    return fit;
}

namespace {

// Uniform in [0, 1) from the generator's raw 64 bits (std::uniform_real_distribution's
// algorithm is the library's choice; this is the same everywhere).
double unit_draw(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }

std::vector<ThreadTie> wrapped_layout(const std::vector<double>& at) {
    std::vector<ThreadTie> ties;
    for (double u : at) ties.push_back({u - std::floor(u), 1.0});
    return ties;
}

}  // namespace

std::vector<std::vector<ThreadTie>> thread_fit_starts(
    int count, int starts, std::uint64_t seed, const std::vector<std::vector<ThreadTie>>& given) {
    if (count < kMinThreads || count > kMaxThreads)
        throw InputError("thread_fit_starts: " + validate_threads(std::vector<ThreadTie>(count)));
    if (starts < 1) throw InputError("a fit needs at least one start, asked for " + std::to_string(starts));
    std::vector<std::vector<ThreadTie>> out;
    for (const auto& ties : given) {
        if (static_cast<int>(ties.size()) != count)
            throw InputError("a start layout has " + std::to_string(ties.size()) + " threads, the fit " +
                             std::to_string(count));
        if (static_cast<int>(out.size()) < starts) out.push_back(ties);
    }
    // Symmetric about the axis through u = c and c + 1/2: K odd, one thread at c and pairs at
    // c +- w i / (m + 1/2); K even, pairs at c +- w (i - 1/2) / m (i = 1..m). w = 1/2 spaces
    // them evenly; smaller w groups them about c.
    const int pairs = count / 2;
    for (double spread : {0.5, 0.3, 0.15})
        for (double centre : {0.0, 0.5}) {
            if (static_cast<int>(out.size()) >= starts) break;
            std::vector<double> at;
            if (count % 2 == 1) at.push_back(centre);
            for (int i = 1; i <= pairs; ++i) {
                const double offset = count % 2 == 1 ? spread * i / (pairs + 0.5) : spread * (i - 0.5) / pairs;
                at.push_back(centre - offset);
                at.push_back(centre + offset);
            }
            out.push_back(wrapped_layout(at));
        }
    std::mt19937_64 random(seed);
    while (static_cast<int>(out.size()) < starts) {
        std::vector<ThreadTie> ties(count);
        for (ThreadTie& t : ties) t.at = unit_draw(random);
        for (ThreadTie& t : ties) t.length_ratio = std::exp(0.6 * unit_draw(random) - 0.3);
        if (validate_threads(ties).empty()) out.push_back(ties);
    }
    return out;
}

ThreadMultiFit fit_threads_from_starts(const Model& model, const Points& target,
                                       double stored_energy_J,
                                       const std::vector<std::vector<ThreadTie>>& starts,
                                       int max_iterations, int threads,
                                       const std::function<std::string(const ThreadFit&)>& acceptable) {
    ThreadMultiFit result;
    const int count = static_cast<int>(starts.size());
    result.starts.resize(count);
    const int workers = threads > 0 ? capped_threads(threads) : omp_get_max_threads();
    // Each start is fitted alone (Ceres on one thread) and written to its own slot: the outcome
    // is the same on any number of threads.
#pragma omp parallel for schedule(dynamic, 1) num_threads(workers)
    for (int i = 0; i < count; ++i) {
        ThreadFitStart& s = result.starts[i];
        s.start = starts[i];
        try {
            s.fit = fit_threads(model, target, stored_energy_J, starts[i], max_iterations);
            s.error = acceptable ? acceptable(s.fit) : std::string();
            s.ok = s.error.empty();
        } catch (const std::exception& e) {
            s.error = e.what();
        }
    }
    for (int i = 0; i < count; ++i)
        if (result.starts[i].ok && (result.best < 0 || result.starts[i].fit.rms_m < result.starts[result.best].fit.rms_m))
            result.best = i;
    return result;
}

nlohmann::ordered_json hold_json(const ThreadHold& hold) {
    nlohmann::ordered_json j;
    j["knot_m"] = {hold.knot_m.x(), hold.knot_m.y()};
    j["length_factor"] = hold.length_factor;
    j["threads"] = nlohmann::ordered_json::array();
    for (const HeldThread& t : hold.threads)
        j["threads"].push_back({{"at", t.at},
                                {"particle", t.attachment.particle},
                                {"tie_m", {tie_point(hold.position, t.attachment).x(),
                                           tie_point(hold.position, t.attachment).y()}},
                                {"length_m", t.length_m},
                                {"tension_N", t.tension_N},
                                {"slack", t.slack}});
    return j;
}

}  // namespace ringjump
