#include <ringjump/sim/step/velocity_stage.hpp>

#include <algorithm>
#include <cmath>

#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

void SolverCounters::add(const SolverCounters& other) {
    rounds += other.rounds;
    factorisations += other.factorisations;
    capped += other.capped;
    left_pulling += other.left_pulling;
    round_limit += other.round_limit;
}

namespace {

// Rows of the stage: edge k is row 2k, turning j is row 2j - 1 (cyclically in 2N). Particle p
// then appears in five consecutive rows, 2p - 3 ... 2p + 1: turning p-1, edge p-1, turning p,
// edge p, turning p+1. Rows are made dimensionless (edges over l, turnings times l) so that
// their scales match.
constexpr int kRowsPerParticle = VelocityStage::kRowsPerParticle;

// Rounds of solve-and-judge in one step at most (measured on the paper's scenes: one in flight,
// 2-6 in contact); the switch caps of the contact law end any cycle well before.
constexpr int kMaxRounds = 50;

}  // namespace

void VelocityStage::set_rows(const Model& model, const Points& x, const BendingGeometry& geometry) {
    const int n = static_cast<int>(x.cols());
    const double l = model.edge_length_m;
    const double turning_scale = model.b_bend > 0 ? l : 0.0;
    rows_.resize(n);
    for (int p = 0; p < n; ++p) {
        ParticleRows& rows = rows_[p];
        for (int i = 0; i < kRowsPerParticle; ++i) rows.row[i] = wrap(2 * p - 3 + i, 2 * n);
        rows.gradient[0] = turning_scale * geometry.gradient[wrap(p - 1, n)].next;
        rows.gradient[1] = edge(x, wrap(p - 1, n)) / l;
        rows.gradient[2] = turning_scale * geometry.gradient[p].self;
        rows.gradient[3] = -edge(x, p) / l;
        rows.gradient[4] = turning_scale * geometry.gradient[wrap(p + 1, n)].previous;
    }
}

void VelocityStage::assemble(const Model& model, double dt) {
    const int n = static_cast<int>(rows_.size());
    const int size = 2 * n;
    const double l = model.edge_length_m;
    const bool damped = model.b_bend > 0;
    if (solver_.size() != size) solver_.resize(size, kRowsPerParticle - 1);
    solver_.clear();
    // band[r (p + 1) + k] = A(r, r + k), k = 0..4, accumulated particle by particle.
    double* band = solver_.upper_band();
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        // Local copies, so that the stores into the band cannot alias them.
        double gx[kRowsPerParticle], gy[kRowsPerParticle];
        for (int i = 0; i < kRowsPerParticle; ++i) {
            gx[i] = rows.gradient[i].x();
            gy[i] = rows.gradient[i].y();
        }
        const double wx = inverse_mass_(0, p), wy = inverse_mass_(1, p);
        for (int i = 0; i < kRowsPerParticle; ++i) {
            const double wgx = wx * gx[i], wgy = wy * gy[i];
            double* entry = band + static_cast<std::size_t>(rows.row[i]) * kRowsPerParticle;
            for (int k = 0; i + k < kRowsPerParticle; ++k) entry[k] += wgx * gx[i + k] + wgy * gy[i + k];
        }
    }
    // Compliance: the dampers' l^2 / (dt b) on turning rows (1 and no coupling when there is no
    // damper); edges are exact. Turning j is row 2j - 1.
    if (model.uniform || !damped) {
        const double turning_compliance = damped ? l * l / (dt * model.b_bend) : 1.0;
        for (int r = 1; r < size; r += 2)
            band[static_cast<std::size_t>(r) * kRowsPerParticle] += turning_compliance;
    } else {
        for (int j = 0; j < n; ++j)
            band[static_cast<std::size_t>(wrap(2 * j - 1, size)) * kRowsPerParticle] +=
                l * l / (dt * model.joint_b_bend(j));
    }
    solver_.factorize();  // K W K^T + D with W > 0 and independent rows: positive definite
}

void VelocityStage::solve(Points& v) {
    const int n = static_cast<int>(rows_.size());
    const int size = 2 * n;
    multipliers_.setZero(size);
    double* rhs = multipliers_.data();
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        const double vx = v_hat_(0, p), vy = v_hat_(1, p);
        for (int i = 0; i < kRowsPerParticle; ++i)
            rhs[rows.row[i]] -= rows.gradient[i].x() * vx + rows.gradient[i].y() * vy;
    }
    solver_.solve(multipliers_);
    chain_.resize(2, n);
    damper_part_.resize(2, n);
    const double* lambda = multipliers_.data();
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        auto row = [&](int i) { return lambda[rows.row[i]]; };
        // Turning rows (even i) are the dampers', edge rows (odd i) the constraints'.
        const Eigen::Vector2d damper =
            row(0) * rows.gradient[0] + row(2) * rows.gradient[2] + row(4) * rows.gradient[4];
        const Eigen::Vector2d edges = row(1) * rows.gradient[1] + row(3) * rows.gradient[3];
        damper_part_.col(p) = damper;
        chain_.col(p) = damper + edges;
        v.col(p) = v_hat_.col(p) + inverse_mass_.col(p).cwiseProduct(chain_.col(p));
    }
}

void VelocityStage::response(const Points& impulse, Points& dv) {
    // The solve's answer is affine in v^, and v^ moves by W dP for an impulse dP on v-.
    v_hat_ = inverse_mass_.cwiseProduct(impulse);
    dv.resize(2, impulse.cols());
    solve(dv);
}

StageReport VelocityStage::apply(const Model& model, const GroundLaw& ground,
                                 const BendingGeometry& geometry, RingState& state,
                                 Points& damper_impulse, Points& contact_impulse) {
    const Points& x = state.position;
    Points& v = state.velocity;
    const int n = static_cast<int>(x.cols());
    // The law is per particle: a non-uniform ring's particles each have their own mass.
    laws_.clear();
    if (!model.uniform) {
        laws_.assign(n, ground);
        for (int j = 0; j < n; ++j) {
            laws_[j].mass = model.mass_kg(j);
            laws_[j].impulse_floor = ground.impulse_floor * model.mass_kg(j) / model.particle_mass_kg;
        }
    }
    auto law_at = [&](int j) -> const GroundLaw& { return laws_.empty() ? ground : laws_[j]; };
    if (static_cast<int>(state.contact.size()) != n) {  // a state that never stepped
        state.contact.assign(n, ContactMode::free);
        state.slide_impulse.setZero(n);
    }
    v_minus_ = v;
    contact_.resize(n);
    for (int j = 0; j < n; ++j)
        contact_[j] = begin_step(law_at(j), state.contact[j], state.slide_impulse(j), x(1, j), v(1, j));
    inverse_mass_.resize(2, n);
    v_hat_.resize(2, n);
    set_rows(model, x, geometry);

    // Rounds: effective masses from the contact modes, solve, judge; the matrix is refactorised
    // only when a mode changed (a sliding particle's friction impulse is on the right side).
    StageReport report;
    bool modes_changed = true, pending = true;
    for (int round = 0; round < kMaxRounds && pending; ++round) {
        for (int j = 0; j < n; ++j) {
            const ContactResponse r = respond(law_at(j), contact_[j], x(1, j), v_minus_.col(j));
            inverse_mass_.col(j) = r.inverse_mass;
            v_hat_.col(j) = r.target_velocity;
        }
        if (modes_changed) {
            assemble(model, ground.dt);
            ++report.solver.factorisations;
        }
        solve(v);
        ++report.solver.rounds;
        modes_changed = false;
        bool impulses_moved = false;
        for (int j = 0; j < n; ++j) {
            const Judgement verdict =
                judge(law_at(j), contact_[j], x(1, j), v_minus_.col(j), v.col(j), chain_.col(j));
            modes_changed |= verdict == Judgement::switched;
            impulses_moved |= verdict == Judgement::slide_impulse_moved;
        }
        pending = modes_changed || impulses_moved;
    }
    report.solver.round_limit = pending;

    damper_impulse = damper_part_;
    contact_impulse.setZero(2, n);
    for (int j = 0; j < n; ++j) {
        state.contact[j] = contact_[j].mode;
        state.slide_impulse(j) = contact_[j].slide_impulse;
        report.solver.capped += contact_[j].capped();
        if (contact_[j].mode == ContactMode::free) continue;
        contact_impulse.col(j) = ground_impulse(law_at(j), v_minus_.col(j), v.col(j), chain_.col(j));
        if (contact_impulse(1, j) < -law_at(j).margin()) ++report.solver.left_pulling;
        if (contact_impulse(1, j) <= 0) continue;  // held at zero force by a switch cap
        report.contact.normal_impulse_Ns += contact_impulse(1, j);
        ++report.contact.contacts;
    }
    return report;
}

}  // namespace ringjump
