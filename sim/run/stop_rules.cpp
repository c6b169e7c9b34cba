#include <ringjump/sim/run/stop_rules.hpp>

#include <algorithm>

#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

Eigen::Vector2d centre(const Model& model, const Points& p) { return centre_of_gravity(p, model.unequal_masses()); }
double rate_up(const Model& model, const Points& v) {
    return model.uniform ? v.row(1).mean() : centre(model, v).y();
}
double rate_sideways(const Model& model, const Points& v) {
    return model.uniform ? v.row(0).mean() : centre(model, v).x();
}

RunContext run_context(const Model& model, double stored_energy_J) {
    const double ring_radius = model.circumference_m / (2 * kPi);
    // Residuals are fractions of dU; a ring storing next to nothing is measured against a
    // hundredth of M g R instead (22 uJ for the paper's ring), so rounding is not an instability.
    const double energy_scale = std::max(stored_energy_J, 0.01 * model.weight_N() * ring_radius);
    // Every point of a closed loop of length L lies no higher above its lowest point than its
    // arc distance s from it, nor than L - s; the mean of min(s, L - s) is L/4, so the centre of
    // gravity is at most L/4 above the lowest point (NOTES item 9 gives L/2, the distance bound
    // in any direction; vertically below the centre it is half that). For the paper's ring,
    // 78.5 mm.
    // A non-uniform ring's bound is its own (model.cpp), for its masses.
    return {model, energy_scale, model.clear_height_m, model.constants.gravity_m_per_s2};
}

std::string step_failure(const StepReport& report, const RingState& state) {
    if (!report.constraints_held) return "the edge-length constraints could not be restored";
    if (!state.position.allFinite() || !state.velocity.allFinite()) return "the state became non-finite";
    return {};
}

bool clear_for_good(const RunContext& run, bool in_contact, double cog_height_m) {
    return !in_contact && cog_height_m > run.clear_height;
}

bool energy_spent(const RunContext& run, const StateEnergy& energy, double apex_m) {
    return energy.total() / run.model.weight_N() <= apex_m;
}

bool worth_a_look_ahead(const RunContext& run, bool in_contact, const RingState& state) {
    const double rising = rate_up(run.model, state.velocity);
    const double cog_height = centre(run.model, state.position).y();
    return !in_contact && rising > 0 && state.position.row(1).minCoeff() > kLookAheadMargin_m &&
           cog_height + rising * rising / (2 * run.gravity) > run.clear_height;
}

}  // namespace ringjump
