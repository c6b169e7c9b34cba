#include <ringjump/optim/search/objective.hpp>

#include <algorithm>

#include <cmath>
#include <limits>
#include <regex>
#include <sstream>

#include <ringjump/sim/model/errors.hpp>

#include <ringjump/optim/calibrate/posterior.hpp>

namespace ringjump::optim {

const char* goal_name(Goal goal) {
    switch (goal) {
        case Goal::height: return "height";
        case Goal::conversion: return "conversion";
        case Goal::distance: return "distance";
    }
    return "height";
}

Goal parse_goal(const std::string& name) {
    if (name == "height") return Goal::height;
    if (name == "conversion") return Goal::conversion;
    if (name == "distance") return Goal::distance;
    throw InputError("unknown objective '" + name + "' (height, conversion or distance)");
}

namespace {

// The number a variable name points at, or InputError naming what the profile lacks.
double& parameter_slot(CurvatureProfile& profile, const std::string& name) {
    // At most 6 digits: no profile holds a million numbers, and stoul is never asked to
    // convert beyond its range.
    static const std::regex indexed(R"(^(cosines|sines|nodes)\[(\d{1,6})\]$)");
    static const std::regex bump(R"(^bumps\[(\d{1,6})\]\.(at|width|height)$)");
    static const std::regex thread(R"(^threads\[(\d{1,6})\]\.(at|length_ratio)$)");
    std::smatch m;
    // The digits of an index; one too long for stoul is past every list's end just the same.
    auto index = [](const std::string& digits) {
        return digits.size() > 9 ? std::numeric_limits<std::size_t>::max() : std::stoul(digits);
    };
    auto out_of_range = [&](std::size_t size) {
        return InputError("variable '" + name + "': the " + basis_name(profile.basis) +
                          " profile has " + std::to_string(size) + " of them");
    };
    if (std::regex_match(name, m, indexed)) {
        const std::string list = m[1];
        const std::size_t i = index(m[2]);
        const bool fourier = profile.basis == CurvatureProfile::Basis::fourier;
        if ((list == "nodes") == fourier)
            throw InputError("variable '" + name + "' does not belong to a " +
                             basis_name(profile.basis) + " profile");
        std::vector<double>& values =
            list == "cosines" ? profile.cosines : list == "sines" ? profile.sines : profile.nodes;
        if (i >= values.size()) throw out_of_range(values.size());
        return values[i];
    }
    if (std::regex_match(name, m, bump)) {
        if (profile.basis != CurvatureProfile::Basis::bumps)
            throw InputError("variable '" + name + "' does not belong to a " +
                             basis_name(profile.basis) + " profile");
        const std::size_t i = index(m[1]);
        if (i >= profile.bumps.size()) throw out_of_range(profile.bumps.size());
        CurvatureProfile::Bump& b = profile.bumps[i];
        return m[2] == "at" ? b.at : m[2] == "width" ? b.width : b.height;
    }
    if (std::regex_match(name, m, thread)) {
        if (profile.basis != CurvatureProfile::Basis::threads)
            throw InputError("variable '" + name + "' does not belong to a " +
                             basis_name(profile.basis) + " profile");
        const std::size_t i = std::stoul(m[1]);
        if (i >= profile.threads.size()) throw out_of_range(profile.threads.size());
        ThreadTie& t = profile.threads[i];
        return m[2] == "at" ? t.at : t.length_ratio;
    }
    throw InputError("variable '" + name + "': expected cosines[i], sines[i], nodes[i], "
                     "bumps[i].at|width|height or threads[i].at|length_ratio");
}

}  // namespace

double profile_parameter(const CurvatureProfile& profile, const std::string& name) {
    CurvatureProfile copy = profile;
    return parameter_slot(copy, name);
}

void set_profile_parameter(CurvatureProfile& profile, const std::string& name, double value) {
    parameter_slot(profile, name) = value;
}

Eigen::VectorXd ShapeObjective::lower() const {
    Eigen::VectorXd v(dimension());
    for (int i = 0; i < dimension(); ++i) v(i) = variables[i].lower;
    return v;
}

Eigen::VectorXd ShapeObjective::upper() const {
    Eigen::VectorXd v(dimension());
    for (int i = 0; i < dimension(); ++i) v(i) = variables[i].upper;
    return v;
}

Eigen::VectorXd ShapeObjective::start() const {
    Eigen::VectorXd x(dimension());
    for (int i = 0; i < dimension(); ++i) {
        const Variable& v = variables[i];
        x(i) = profile_parameter(base.profile, v.name);
        if (x(i) < v.lower || x(i) > v.upper) {
            std::ostringstream out;
            out << "variable '" << v.name << "': its start value " << x(i) << " is outside ["
                << v.lower << ", " << v.upper << "]";
            throw InputError(out.str());
        }
    }
    return x;
}

ShapeSpec ShapeObjective::spec_at(const Eigen::VectorXd& x) const {
    ShapeSpec spec = base;
    for (int i = 0; i < dimension(); ++i) set_profile_parameter(spec.profile, variables[i].name, x(i));
    return spec;
}

ShapeObjective ShapeObjective::exploring() const {
    ShapeObjective coarse = *this;
    if (!explore_dt_s) return coarse;
    coarse.run.dt_s = *explore_dt_s;
    // The exploration step is chosen for a uniform strip; a stiffer or lighter stretch shortens
    // the stable step (the bending spring is explicit), by as much as it shortens the estimate.
    if (!model.uniform) {
        PhysicalConstants strip = model.constants;
        strip.segments.clear();
        strip.payloads.clear();
        const double ratio = estimate_stable_step(model) / estimate_stable_step(make_model(strip, model.particles));
        coarse.run.dt_s = *explore_dt_s * std::min(1.0, ratio);
    }
    return coarse;
}

void validate(const ShapeObjective& objective) {
    if (objective.variables.empty()) throw InputError("no variables to search");
    for (std::size_t i = 0; i < objective.variables.size(); ++i) {
        const Variable& v = objective.variables[i];
        for (std::size_t j = 0; j < i; ++j)
            if (objective.variables[j].name == v.name)
                throw InputError("variable '" + v.name + "' is listed twice");
        if (!(std::isfinite(v.lower) && std::isfinite(v.upper) && v.lower < v.upper))
            throw InputError("variable '" + v.name + "': its bounds must be finite with lower < upper");
    }
    if (const std::string problem = objective.base.profile.validate(); !problem.empty())
        throw InputError("the base shape: " + problem);
    if (objective.explore_dt_s && !(*objective.explore_dt_s > 0 && std::isfinite(*objective.explore_dt_s)))
        throw InputError("explore_dt_s must be a positive step");
    (void)objective.start();  // names exist, start inside the bounds
}

Constraints validity_constraints(const ShapeValidity& validity) {
    if (!validity.closed) {
        const double c = 1 + validity.closure_gap_m / 1e-3 + validity.hold_violation_m / 1e-3;
        return {c, c, c};
    }
    // A thread-held shape that cannot be held as laid out counts with the clearance, in mm.
    return {std::max(-validity.self_clearance_m, validity.hold_violation_m) / 1e-3,
            -validity.strain_margin / (validity.max_strain + validity.strain_margin),
            validity.stand_offset_m / 1e-3};
}

Evaluation evaluate(const ShapeObjective& objective, const Eigen::VectorXd& x) {
    Evaluation e;
    const ShapeSpec spec = objective.spec_at(x);
    ShapeResult shape;
    try {
        shape = build_shape(objective.model, spec);
    } catch (const InputError&) {
        // A profile the builder cannot use at all (zero on every free particle): as far from
        // valid as a shape that does not close.
        shape.validity.closed = false;
        shape.validity.closure_gap_m = 1e-3;
    }
    e.constraints = validity_constraints(shape.validity);
    double violation = 0;
    for (double c : e.constraints) violation += std::max(c, 0.0);
    if (!std::isfinite(violation)) violation = 1e6;
    // With a height to reach, a valid jump below it scores in (-1, 0); every invalid shape is
    // then put below that, so the order stays: reaches it > valid but low > invalid > unstable.
    if (objective.min_height_m > 0) violation += 1;
    if (!shape.validity.valid()) {
        e.score = -violation;
        return e;
    }
    e.outcome = simulate({objective.model, shape.position}, objective.run);
    if (e.outcome.status != RunStatus::ok) {
        e.unstable = true;
        e.score = -violation - 1;
        return e;
    }
    const auto goal_of = [&](const Outcome& o) {
        switch (objective.goal) {
            case Goal::height: return o.apex_height_m;
            case Goal::conversion: return std::max(o.conversion, 0.0);
            case Goal::distance: return std::abs(o.horizontal_displacement_m);
        }
        return o.apex_height_m;
    };
    // Below the height asked, a jump is infeasible: scored by its shortfall relative to that
    // height (in (-1, 0), below every feasible distance), so the search climbs back to it.
    if (objective.min_height_m > 0 && e.outcome.apex_height_m < objective.min_height_m) {
        e.score = -(objective.min_height_m - e.outcome.apex_height_m) / objective.min_height_m;
        return e;
    }
    if (!objective.robust) {
        e.valid = true;
        e.score = goal_of(e.outcome);
        return e;
    }
    // Each draw's ring builds the shape at the stored energy, as the calibration simulated its
    // rows. A draw whose shape is invalid or whose run is unstable makes the shape unusable:
    // a design that fails on a plausible ring is not robust.
    const RobustGoal& robust = *objective.robust;
    const int draws = static_cast<int>(robust.draws.size());
    std::vector<double> goals(robust.draws.size(), 0.0);
    std::vector<char> failed(robust.draws.size(), 0);
#pragma omp parallel for schedule(dynamic)
    for (int d = 0; d < draws; ++d) {
        try {
            const Model model = make_model(robust.draws[static_cast<std::size_t>(d)], objective.model.particles);
            const ShapeResult drawn = build_shape(model, spec);
            if (!drawn.validity.valid()) {
                failed[static_cast<std::size_t>(d)] = 1;
                continue;
            }
            const Outcome o = simulate({model, drawn.position}, objective.run);
            if (o.status != RunStatus::ok) failed[static_cast<std::size_t>(d)] = 1;
            else goals[static_cast<std::size_t>(d)] = goal_of(o);
        } catch (const std::exception&) {
            failed[static_cast<std::size_t>(d)] = 1;
        }
    }
    for (char f : failed)
        if (f) {
            e.unstable = true;
            e.score = -violation - 1;
            return e;
        }
    e.valid = true;
    e.draw_goals = goals;
    if (robust.quantile) {
        std::sort(goals.begin(), goals.end());
        e.score = quantile_of_sorted(goals, robust.q);
    } else {
        double sum = 0;
        for (double g : goals) sum += g;
        e.score = sum / static_cast<double>(goals.size());
    }
    return e;
}

}  // namespace ringjump::optim
