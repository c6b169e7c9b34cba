#include <ringjump/sim/shapes/threads.hpp>

#include <ringjump/sim/forces/bending.hpp>

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include <omp.h>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/geometry.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/shapes/polygons.hpp>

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
// A numerical kernel, kept whole: the Ceres problem, its augmented-Lagrangian rounds and their
// stop tests share the multipliers and the solution, and read best as one loop.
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

// A numerical kernel, kept whole: the continuation in the common length factor and the
// bracketed secant after it carry one bracket and one warm start between their stages.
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

std::string hold_geometry_problems(const ThreadHold& hold, double& violation_m) {
    std::ostringstream out;
    add_geometry_problems(hold, out, violation_m);
    return out.str();
}

void place_hold_on_ground(ThreadHold& hold) {
    const Eigen::Vector2d shift(-hold.position.row(0).mean(), -hold.position.row(1).minCoeff());
    hold.position.colwise() += shift;
    hold.knot_m += shift;
}

}  // namespace ringjump
