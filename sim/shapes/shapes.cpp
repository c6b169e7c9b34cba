// The curvature-profile family (shapes.hpp): a profile at a stored energy closed into a ring,
// its validity, its resting orientation, and the shapes threads hold.
#include <ringjump/sim/shapes/shapes.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <Eigen/LU>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <ringjump/sim/forces/constraints.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/forces/bending.hpp>
#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

namespace {

struct Unknowns {
    double amplitude, c0, c1, d1;
};

struct FamilySetup {
    std::vector<double> f;     // profile samples
    std::vector<char> fixed;   // particle held straight
    std::vector<double> cosine, sine;
};

Eigen::VectorXd family_theta(const Model& model, const FamilySetup& setup, const Unknowns& z) {
    const int n = model.particles;
    Eigen::VectorXd theta(n);
    for (int j = 0; j < n; ++j)
        theta(j) = setup.fixed[j] ? -model.rest_turning_rad
                                  : z.amplitude * setup.f[j] + z.c0 + z.c1 * setup.cosine[j] +
                                        z.d1 * setup.sine[j];
    return theta;
}

// End of the last edge minus the start of the first, for the polygon of these angles.
Eigen::Vector2d closure_gap(const Model& model, const Eigen::VectorXd& theta) {
    const int n = model.particles;
    Eigen::Vector2d end = Eigen::Vector2d::Zero();
    double direction = 0.5 * (model.rest_turning_rad + theta(0));
    for (int j = 0; j < n; ++j) {
        end += model.edge_length_m * Eigen::Vector2d(std::cos(direction), std::sin(direction));
        direction += model.rest_turning_rad + theta((j + 1) % n);
    }
    return end;
}

Eigen::Vector4d family_residual(const Model& model, const FamilySetup& setup, const Unknowns& z,
                                double target_J) {
    const Eigen::VectorXd theta = family_theta(model, setup, z);
    const Eigen::Vector2d gap = closure_gap(model, theta) / model.circumference_m;
    return {bending_energy_of_angles(model, theta) / target_J - 1.0, theta.sum() / (2 * kPi),
            gap.x(), gap.y()};
}

// Horizontal distance of the centre of gravity outside the span of the lowest particles.
double stand_offset(const Points& x, const Eigen::VectorXd* masses) {
    const double lowest = x.row(1).minCoeff();
    const double tolerance = 1e-12 * (x.row(1).maxCoeff() - lowest + 1e-3);
    double left = std::numeric_limits<double>::infinity(), right = -left;
    for (int j = 0; j < x.cols(); ++j)
        if (x(1, j) <= lowest + tolerance) {
            left = std::min(left, x(0, j));
            right = std::max(right, x(0, j));
        }
    const double centre = masses ? centre_of_gravity(x, masses).x() : x.row(0).mean();
    const double slack = 1e-12;  // rounding of a shape symmetric about its support
    if (centre < left - slack) return left - centre;
    if (centre > right + slack) return centre - right;
    return 0.0;
}

// Turns x so it rests on the hull edge nearest its centre of gravity (the orientation of least
// potential energy among those it can rest in: the centre projects inside that edge).
void rotate_to_resting(Points& x, const Eigen::VectorXd* masses) {
    const std::vector<int> hull = convex_hull_indices(x);
    const Eigen::Vector2d centre = centre_of_gravity(x, masses);
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2d best_direction(1, 0);
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const Eigen::Vector2d a = x.col(hull[i]), b = x.col(hull[(i + 1) % hull.size()]);
        const Eigen::Vector2d along = (b - a).normalized();
        const double distance = std::abs(along.x() * (centre - a).y() - along.y() * (centre - a).x());
        if (distance < best) {
            best = distance;
            best_direction = along;
        }
    }
    // Rotate so that the edge runs along +x (the hull is counterclockwise: its interior above).
    const double angle = -std::atan2(best_direction.y(), best_direction.x());
    Eigen::Matrix2d r;
    r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
    x = r * x;
}

}  // namespace


bool ShapeValidity::valid() const {
    return closed && self_clearance_m >= 0 && strain_margin >= 0 && stand_offset_m == 0 &&
           hold_problem.empty();
}

std::string ShapeValidity::problems() const {
    std::ostringstream out;
    auto add = [&](const std::string& what) { out << (out.tellp() > 0 ? "; " : "") << what; };
    if (!closed && !hold_problem.empty()) return hold_problem;  // no equilibrium
    if (!closed) {
        std::ostringstream gap;
        gap << "it cannot close at this energy (closure gap " << closure_gap_m * 1e3
            << " mm, energy error " << energy_error << ")";
        add(gap.str());
        return out.str();
    }
    if (self_clearance_m < 0) {
        std::ostringstream m;
        m << "it comes " << -self_clearance_m * 1e3 << " mm closer to itself than allowed";
        add(m.str());
    }
    if (strain_margin < 0) {
        std::ostringstream m;
        m << "it bends past the elastic limit (surface strain " << max_strain << ", yield "
          << max_strain + strain_margin << ")";
        add(m.str());
    }
    if (stand_offset_m > 0) {
        std::ostringstream m;
        m << "it cannot stand: its centre of gravity is " << stand_offset_m * 1e3
          << " mm outside its support";
        add(m.str());
    }
    if (!hold_problem.empty()) add(hold_problem);
    return out.str();
}

namespace {

double max_surface_strain(const Model& model, const ShapeLimits& limits, const Eigen::VectorXd& theta) {
    double strain = 0;
    for (int j = 0; j < theta.size(); ++j)
        strain = std::max(strain, std::abs(model.rest_turning_rad + theta(j)) /
                                      model.edge_length_m * 0.5 * limits.thickness_m);
    return strain;
}

// The shape its threads hold: the equilibrium, then the validity of the shape and the hold.
ShapeResult build_thread_shape(const Model& model, const ShapeSpec& spec) {
    ShapeResult result;
    ShapeValidity& v = result.validity;
    ThreadHold hold;
    try {
        hold = hold_at_energy(model, spec.profile.threads, spec.stored_energy_J);
    } catch (const InputError& e) {
        v.closed = false;
        v.hold_problem = e.what();
        v.hold_violation_m = 1e-3;
        result.position = Points::Zero(2, model.particles);
        result.theta = Eigen::VectorXd::Zero(model.particles);
        return result;
    }
    v.closed = true;
    v.energy_error = std::abs(hold.bending_energy_J / spec.stored_energy_J - 1);
    // The particles the ground carries in the equilibrium: its support.
    double left = std::numeric_limits<double>::infinity(), right = -left;
    for (int j = 0; j < model.particles; ++j)
        if (hold.position(1, j) < 0) {
            left = std::min(left, hold.position(0, j));
            right = std::max(right, hold.position(0, j));
        }
    const double centre = centre_of_gravity(hold.position, model.unequal_masses()).x();
    v.stand_offset_m = centre < left ? left - centre : centre > right ? centre - right : 0.0;
    // Placed as every shape: lowest particle on the ground (the weight's 1e-8 m of sinking undone).
    place_hold_on_ground(hold);
    result.position = hold.position;
    result.theta = turning_angles(result.position).array() - model.rest_turning_rad;
    const ShapeLimits limits = shape_limits(spec, model);
    v.self_clearance_m = min_self_distance(result.position) - limits.self_gap_m;
    v.max_strain = max_surface_strain(model, limits, result.theta);
    v.strain_margin = limits.yield_strain - v.max_strain;
    v.hold_problem = hold_problems(hold, v.hold_violation_m);
    result.hold = std::move(hold);
    return result;
}

}  // namespace

ShapeLimits shape_limits(const ShapeSpec& spec, const Model& model) {
    const PhysicalConstants& ring = model.constants;
    ShapeLimits limits;
    limits.thickness_m = spec.thickness_m.value_or(ring.strip_thickness_m);
    limits.self_gap_m = spec.self_gap_m.value_or(self_gap_of_strip(ring.strip_thickness_m));
    limits.yield_strain = spec.yield_strain.value_or(ring.yield_strain);
    return limits;
}

namespace {

// The family's samples on one model: the profile, the particles held straight, the energy they
// store, how many bend.
struct Family {
    FamilySetup setup;
    int free_count = 0;
    double fixed_energy_J = 0;
};

Family family_of(const Model& model, const ShapeSpec& spec) {
    const int n = model.particles;
    Family family;
    FamilySetup& setup = family.setup;
    setup.f = spec.profile.sample(n);
    setup.fixed.assign(n, 0);
    setup.cosine.resize(n);
    setup.sine.resize(n);
    for (int j = 0; j < n; ++j) {
        setup.cosine[j] = std::cos(2 * kPi * j / n);
        setup.sine[j] = std::sin(2 * kPi * j / n);
    }
    for (const CurvatureProfile::FlatRun& run : spec.profile.flat_runs) {
        const int centre = static_cast<int>(std::lround(run.at * n));
        const int count = run.particles_at(n);
        const int first = centre - (count - 1) / 2;
        for (int k = 0; k < count; ++k) setup.fixed[wrap(first + k, n)] = 1;
    }
    double free_square = 0;
    for (int j = 0; j < n; ++j) {
        if (setup.fixed[j]) {
            family.fixed_energy_J += 0.5 * model.joint_k_bend(j) * model.rest_turning_rad * model.rest_turning_rad;
        } else {
            ++family.free_count;
            free_square += setup.f[j] * setup.f[j];
        }
    }
    if (family.free_count < 8) throw InputError("the flat runs leave fewer than 8 particles free to bend");
    if (family.fixed_energy_J >= spec.stored_energy_J) {
        std::ostringstream out;
        out << "the flat runs alone store " << family.fixed_energy_J << " J, more than the "
            << spec.stored_energy_J << " J asked for";
        throw InputError(out.str());
    }
    if (free_square == 0) throw InputError("the curvature profile is zero on every free particle");
    return family;
}

// The linearised solution: the turning adds up to 2 pi when the free angles have zero mean, and
// to first order about the circle the ring closes when their n = 1 Fourier components vanish;
// then scaled to the energy (theta is linear in the unknowns).
Unknowns linear_start(const Model& model, const Family& family, double target_J) {
    const int n = model.particles;
    const FamilySetup& setup = family.setup;
    double mean_f = 0, fc = 0, fs = 0, cc = 0, ss = 0;
    for (int j = 0; j < n; ++j)
        if (!setup.fixed[j]) mean_f += setup.f[j] / family.free_count;
    for (int j = 0; j < n; ++j)
        if (!setup.fixed[j]) {
            fc += (setup.f[j] - mean_f) * setup.cosine[j];
            fs += (setup.f[j] - mean_f) * setup.sine[j];
            cc += setup.cosine[j] * setup.cosine[j];
            ss += setup.sine[j] * setup.sine[j];
        }
    Unknowns guess{1.0, -mean_f, -fc / cc, -fs / ss};
    double free_energy = 0;
    const Eigen::VectorXd theta = family_theta(model, setup, guess);
    for (int j = 0; j < n; ++j)
        if (!setup.fixed[j]) free_energy += 0.5 * model.joint_k_bend(j) * theta(j) * theta(j);
    const double scale = std::sqrt(std::max(target_J - family.fixed_energy_J, 0.0) / free_energy);
    return Unknowns{scale, -mean_f * scale, -fc / cc * scale, -fs / ss * scale};
}

// Newton on (A, c0, c1, d1), Jacobian by central differences, with step halving. Returns the
// residual left.
Eigen::Vector4d newton(const Model& model, const FamilySetup& setup, Unknowns& z, double target_J) {
    Eigen::Vector4d r = family_residual(model, setup, z, target_J);
    for (int iteration = 0; iteration < 40 && r.cwiseAbs().maxCoeff() > 1e-15; ++iteration) {
        Eigen::Matrix4d jacobian;
        for (int i = 0; i < 4; ++i) {
            const double h = 1e-7;
            Unknowns plus = z, minus = z;
            (&plus.amplitude)[i] += h;
            (&minus.amplitude)[i] -= h;
            jacobian.col(i) = (family_residual(model, setup, plus, target_J) -
                               family_residual(model, setup, minus, target_J)) /
                              (2 * h);
        }
        const Eigen::Vector4d step = jacobian.fullPivLu().solve(-r);
        if (!step.allFinite()) break;
        double fraction = 1.0;
        bool improved = false;
        for (int halving = 0; halving < 30; ++halving, fraction *= 0.5) {
            Unknowns trial = z;
            for (int i = 0; i < 4; ++i) (&trial.amplitude)[i] += fraction * step(i);
            const Eigen::Vector4d trial_r = family_residual(model, setup, trial, target_J);
            if (trial_r.norm() < r.norm()) {
                z = trial;
                r = trial_r;
                improved = true;
                break;
            }
        }
        if (!improved) break;
    }
    return r;
}

// The unknowns at the stored energy: Newton from the linear start, or, far from the circle where
// that start is outside Newton's reach, the solution followed up from a small energy.
Eigen::Vector4d solve_family(const Model& model, const Family& family, double stored_energy_J,
                             Unknowns& z) {
    z = linear_start(model, family, stored_energy_J);
    Eigen::Vector4d r = newton(model, family.setup, z, stored_energy_J);
    if (r.cwiseAbs().maxCoeff() <= 1e-12) return r;
    const int stages = 24;
    const double base = family.fixed_energy_J;
    for (int k = 1; k <= stages; ++k) {
        const double target = base + (stored_energy_J - base) * k / stages;
        if (k == 1) {
            z = linear_start(model, family, target);
        } else {  // rescale the previous solution to the new energy as the next guess
            const double previous = base + (stored_energy_J - base) * (k - 1) / stages;
            const double scale = std::sqrt((target - base) / (previous - base));
            z = Unknowns{z.amplitude * scale, z.c0 * scale, z.c1 * scale, z.d1 * scale};
        }
        r = newton(model, family.setup, z, target);
    }
    return r;
}

// A closed shape's distances from the validity limits, and its resting orientation.
void check_and_place(const Model& model, const ShapeSpec& spec, ShapeResult& result) {
    ShapeValidity& v = result.validity;
    const ShapeLimits limits = shape_limits(spec, model);
    v.self_clearance_m =
        min_self_distance(result.position, self_neighbour_arc(limits.self_gap_m)) - limits.self_gap_m;
    v.max_strain = max_surface_strain(model, limits, result.theta);
    v.strain_margin = limits.yield_strain - v.max_strain;
    v.stand_offset_m = stand_offset(result.position, model.unequal_masses());
    if (v.stand_offset_m > 0 && spec.rotate_to_rest) {
        rotate_to_resting(result.position, model.unequal_masses());
        v.rotated = true;
        v.stand_offset_m = stand_offset(result.position, model.unequal_masses());
    }
    place_on_ground(result.position);
}

}  // namespace

ShapeResult build_shape(const Model& model, const ShapeSpec& spec) {
    if (!(spec.stored_energy_J > 0) || !std::isfinite(spec.stored_energy_J)) {
        std::ostringstream out;
        out << std::setprecision(6) << "stored energy " << spec.stored_energy_J << " J must be positive and finite";
        throw InputError(out.str());
    }
    if (spec.profile.basis == CurvatureProfile::Basis::threads) {
        if (const std::string problem = spec.profile.validate(); !problem.empty())
            throw InputError(problem);
        return build_thread_shape(model, spec);
    }
    const Family family = family_of(model, spec);
    Unknowns z{};
    const Eigen::Vector4d r = solve_family(model, family, spec.stored_energy_J, z);
    ShapeResult result;
    result.amplitude = z.amplitude;
    result.closure[0] = z.c0;
    result.closure[1] = z.c1;
    result.closure[2] = z.d1;
    result.theta = family_theta(model, family.setup, z);
    ShapeValidity& v = result.validity;
    v.closure_gap_m = closure_gap(model, result.theta).norm();
    v.energy_error = std::abs(r(0));
    v.closed = v.closure_gap_m <= 1e-12 && v.energy_error <= 1e-9 && std::abs(r(1)) <= 1e-12 &&
               z.amplitude > 0;
    result.position = ring_from_bending_angles(model, result.theta);
    if (v.closed) check_and_place(model, spec, result);
    return result;
}

Points make_shape(const Model& model, const ShapeSpec& spec, const std::string& what) {
    ShapeResult result = build_shape(model, spec);
    if (!result.validity.valid())
        throw InputError(what + " cannot be built: " + result.validity.problems());
    return std::move(result.position);
}

namespace {

std::string readable_number(double x) {
    std::ostringstream out;
    out << std::setprecision(6) << x;
    return out.str();
}

}  // namespace

Points oval_shape(const Model& model, double stored_energy_J, std::optional<double> self_gap_m) {
    if (!(stored_energy_J >= 0) || !std::isfinite(stored_energy_J))
        throw InputError("stored energy " + readable_number(stored_energy_J) +
                         " J must be finite and non-negative");

    if (stored_energy_J == 0) {  // the circle itself
        Points x = ring_from_bending_angles(model, Eigen::VectorXd::Zero(model.particles));
        place_on_ground(x);
        return x;
    }
    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::fourier;
    spec.profile.cosines = {-1.0};  // theta_j = -a cos(4 pi j / N)
    spec.profile.sines = {0.0};
    spec.stored_energy_J = stored_energy_J;
    spec.self_gap_m = self_gap_m;
    std::ostringstream what;
    what << "the oval at " << stored_energy_J << " J";
    return make_shape(model, spec, what.str());
}


}  // namespace ringjump
