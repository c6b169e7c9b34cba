#include "velocity_stage.hpp"

#include <algorithm>
#include <cmath>

#include "geometry.hpp"

namespace ringjump {

namespace {

// Rows of the stage: edge k is row 2k, turning j is row 2j - 1 (cyclically in 2N). Particle p
// then appears in five consecutive rows, 2p - 3 ... 2p + 1: turning p-1, edge p-1, turning p,
// edge p, turning p+1. Rows are made dimensionless (edges over l, turnings times l) so that
// their scales match.
constexpr int kRowsPerParticle = VelocityStage::kRowsPerParticle;
using ParticleRows = VelocityStage::ParticleRows;

ParticleRows particle_rows(const Points& x, const BendingGeometry& geometry, int p,
                           double edge_length, double turning_scale) {
    const int n = static_cast<int>(x.cols());
    ParticleRows rows;
    rows.first = wrap(2 * p - 3, 2 * n);
    rows.gradient[0] = turning_scale * geometry.gradient[wrap(p - 1, n)].next;
    rows.gradient[1] = edge(x, wrap(p - 1, n)) / edge_length;
    rows.gradient[2] = turning_scale * geometry.gradient[p].self;
    rows.gradient[3] = -edge(x, p) / edge_length;
    rows.gradient[4] = turning_scale * geometry.gradient[wrap(p + 1, n)].previous;
    return rows;
}

}  // namespace

void VelocityStage::assemble(const Model& model, double dt) {
    const int n = static_cast<int>(rows_.size());
    const int size = 2 * n;
    const double l = model.edge_length_m;
    const bool damped = model.b_bend > 0;
    // band(r, k) = A(r, r + k), k = 0..4, accumulated particle by particle.
    std::vector<double>& band = band_;
    band.assign(static_cast<std::size_t>(size) * kRowsPerParticle, 0.0);
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        const Eigen::Vector2d w = inverse_mass_.col(p);
        for (int i = 0; i < kRowsPerParticle; ++i) {
            const Eigen::Vector2d weighted = w.cwiseProduct(rows.gradient[i]);
            const int row = wrap(rows.first + i, size);
            for (int k = 0; i + k < kRowsPerParticle; ++k)
                band[static_cast<std::size_t>(row) * kRowsPerParticle + k] +=
                    weighted.dot(rows.gradient[i + k]);
        }
    }
    // Compliance: the dampers' l^2 / (dt b) on turning rows (1 and no coupling when there is no
    // damper); edges are exact.
    const double turning_compliance = damped ? l * l / (dt * model.b_bend) : 1.0;
    for (int r = 1; r < size; r += 2)
        band[static_cast<std::size_t>(r) * kRowsPerParticle] += turning_compliance;

    if (solver_.size() != size) solver_.resize(size, kRowsPerParticle - 1);
    solver_.set_upper_band(band.data());
    solver_.factorize();  // K W K^T + D with W > 0 and independent rows: positive definite
}

void VelocityStage::solve(const Points& v_hat, Points& v) {
    const int n = static_cast<int>(rows_.size());
    const int size = 2 * n;
    multipliers_.setZero(size);
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        for (int i = 0; i < kRowsPerParticle; ++i)
            multipliers_(wrap(rows.first + i, size)) -= rows.gradient[i].dot(v_hat.col(p));
    }
    solver_.solve(multipliers_);
    chain_.resize(2, n);
    damper_part_.resize(2, n);
    for (int p = 0; p < n; ++p) {
        const ParticleRows& rows = rows_[p];
        Eigen::Vector2d damper = Eigen::Vector2d::Zero(), edges = Eigen::Vector2d::Zero();
        for (int i = 0; i < kRowsPerParticle; ++i) {
            const double lambda = multipliers_(wrap(rows.first + i, size));
            (i % 2 == 0 ? damper : edges) += lambda * rows.gradient[i];
        }
        damper_part_.col(p) = damper;
        chain_.col(p) = damper + edges;
        v.col(p) = v_hat.col(p) + inverse_mass_.col(p).cwiseProduct(chain_.col(p));
    }
}

void VelocityStage::reset() {
    contact_.clear();
    slide_impulse_.resize(0);
}

namespace {

// Which particles touch, stick or slide is found by rounds of solve-and-check. The normal
// contact alone is a convex problem, yet switching one round at a time can cycle: a particle at
// the rim of a contact patch, exactly at zero force, presses when free and pulls when held.
// Friction adds genuine choices. So each particle may switch on/off, and stick/slide, at most
// kMaxSwitches times a step; after that it keeps its state until the next step. Measured on
// the paper's scenes: one round in flight, 2-6 in contact; the particles that reach the limit
// sit at zero force or at the edge of the friction cone.
constexpr int kMaxSwitches = 3;
constexpr int kMaxRounds = 50;
// Held: the ground grips a sticking particle as a tangential mass kGripMass times its own, so
// it creeps at 1e-4 of the velocity it would have. Not infinite: a row of held particles with
// free ones between, all on a flat ground, would leave the edge constraints along it
// redundant. Not larger: the solve's rounding grows with the ratio of masses, and at 1e6 it
// broke a symmetric ring's symmetry (1e-6 m at its first landing; at 1e4 it stays symmetric to
// 1e-12 m).
constexpr double kGripMass = 1e4;
// Decisions need a margin beyond rounding, or mirror-image particles of a symmetric ring can
// decide differently: 1e-10 m/s (as an impulse, times the particle's mass).
constexpr double kVelocityMargin = 1e-10;

}  // namespace

void VelocityStage::start_step(const Model& model, const Points& x, double dt, const Points& v) {
    const int n = static_cast<int>(x.cols());
    const double k = model.k_ground, b = model.b_ground;
    v_minus_ = v;
    // Start from the last step's contacts (a contact usually stays as it was, sticking or
    // sliding: Coulomb friction has a memory), adding the particles that would enter the
    // ground within this step.
    if (static_cast<int>(contact_.size()) != n) {
        contact_.assign(n, Contact::none);
        slide_impulse_.setZero(n);
    }
    on_off_switches_.assign(n, 0);
    friction_switches_.assign(n, 0);
    slid_.assign(n, false);
    resting_impulse_.resize(n);
    for (int j = 0; j < n; ++j) {
        const double height = x(1, j);
        if (contact_[j] == Contact::none && height + dt * v(1, j) < 0) contact_[j] = Contact::stick;
        if (contact_[j] == Contact::slide) slid_[j] = true;
        resting_impulse_(j) = (dt * k - b) * penetration(height);
    }
    inverse_mass_.resize(2, n);
    v_hat_.resize(2, n);
}

void VelocityStage::set_effective_masses(const Model& model, const Points& x, double dt) {
    const double m = model.particle_mass_kg;
    // The Voigt element's impulse P_n = dt k d0 + b (d1 - d0), with d1 = -(y + dt v+_y), is
    // contact_mass (-y / dt - v+_y) + resting_impulse as a function of v+_y: an added mass
    // dt b in y, with the spring and the present penetration on the right side.
    const double contact_mass = dt * model.b_ground;
    for (int j = 0; j < static_cast<int>(x.cols()); ++j) {
        const Eigen::Vector2d vj = v_minus_.col(j);
        if (contact_[j] == Contact::none) {
            inverse_mass_.col(j).setConstant(1.0 / m);
            v_hat_.col(j) = vj;
            continue;
        }
        inverse_mass_(1, j) = 1.0 / (m + contact_mass);
        v_hat_(1, j) = (m * vj.y() - contact_mass * x(1, j) / dt + resting_impulse_(j)) /
                       (m + contact_mass);
        if (contact_[j] == Contact::stick) {
            inverse_mass_(0, j) = 1.0 / (m + kGripMass * m);
            v_hat_(0, j) = vj.x() / (1 + kGripMass);
        } else {
            inverse_mass_(0, j) = 1.0 / m;
            v_hat_(0, j) = vj.x() + slide_impulse_(j) / m;
        }
    }
}

VelocityStage::RoundChange VelocityStage::judge_contacts(const Model& model, const Points& x,
                                                         double dt, const Points& v) {
    const double m = model.particle_mass_kg;
    const double contact_mass = dt * model.b_ground;
    const double mu_static = model.constants.mu_static, mu_kinetic = model.constants.mu_kinetic;
    const double margin = m * kVelocityMargin;
    RoundChange change;
    for (int j = 0; j < static_cast<int>(x.cols()); ++j) {
        const bool may_switch_contact = on_off_switches_[j] < kMaxSwitches;
        const bool may_switch_friction = friction_switches_[j] < kMaxSwitches;
        if (contact_[j] == Contact::none) {
            const double depth_after = -(x(1, j) + dt * v(1, j));
            if (may_switch_contact &&
                contact_mass * depth_after / dt + resting_impulse_(j) > margin) {
                // It would press: in contact, sliding if it slid already in this step.
                contact_[j] = slid_[j] ? Contact::slide : Contact::stick;
                ++on_off_switches_[j];
                change.contact_set = true;
            }
            continue;
        }
        const double normal = m * (v(1, j) - v_minus_(1, j)) - chain_(1, j);
        const double pressing = std::max(normal, 0.0);
        if (contact_[j] == Contact::stick && may_switch_friction) {
            // Friction first: a particle held with a grip it cannot have slides, and only then
            // is its contact judged (being held can be what lifts it).
            const double needed = m * (v(0, j) - v_minus_(0, j)) - chain_(0, j);
            if (std::abs(needed) > mu_static * pressing + margin) {
                contact_[j] = Contact::slide;
                slid_[j] = true;
                slide_impulse_(j) = std::copysign(mu_kinetic * pressing, needed);
                ++friction_switches_[j];
                change.contact_set = true;
                continue;
            }
        }
        if (normal < -margin && may_switch_contact) {  // the element would pull: it lets go
            contact_[j] = Contact::none;
            ++on_off_switches_[j];
            change.contact_set = true;
            continue;
        }
        if (contact_[j] != Contact::slide) continue;
        if (v(0, j) * slide_impulse_(j) > kVelocityMargin * std::abs(slide_impulse_(j)) &&
            may_switch_friction) {
            contact_[j] = Contact::stick;  // friction would reverse the sliding: it holds
            ++friction_switches_[j];
            change.contact_set = true;
            continue;
        }
        const double updated = std::copysign(mu_kinetic * pressing, slide_impulse_(j));
        if (std::abs(updated - slide_impulse_(j)) > 1e-9 * std::abs(updated))
            change.slide_impulse = true;
        slide_impulse_(j) = updated;
    }
    return change;
}

ContactStep VelocityStage::apply(const Model& model, const Points& x,
                                 const BendingGeometry& geometry, double dt, Points& v,
                                 Points& damper_impulse, Points& contact_impulse) {
    const int n = static_cast<int>(x.cols());
    const double m = model.particle_mass_kg;
    start_step(model, x, dt, v);
    rows_.resize(n);
    const double turning_scale = model.b_bend > 0 ? model.edge_length_m : 0.0;
    for (int p = 0; p < n; ++p)
        rows_[p] = particle_rows(x, geometry, p, model.edge_length_m, turning_scale);
    // Rounds: effective masses from the contact set, solve, judge; the matrix is refactorised
    // only when the set changed (a sliding particle's friction impulse is on the right side).
    bool contact_set_changed = true;
    for (int round = 0; round < kMaxRounds; ++round) {
        set_effective_masses(model, x, dt);
        if (contact_set_changed) assemble(model, dt);
        solve(v_hat_, v);
        const RoundChange change = judge_contacts(model, x, dt, v);
        contact_set_changed = change.contact_set;
        if (!change.contact_set && !change.slide_impulse) break;
    }

    ContactStep step;
    damper_impulse = damper_part_;
    contact_impulse.setZero(2, n);
    for (int j = 0; j < n; ++j) {
        if (contact_[j] == Contact::none) continue;
        contact_impulse.col(j) = m * (v.col(j) - v_minus_.col(j)) - chain_.col(j);
        if (contact_impulse(1, j) <= 0) continue;  // held at zero force (see kMaxSwitches)
        step.normal_impulse_Ns += contact_impulse(1, j);
        ++step.contacts;
    }
    return step;
}

}  // namespace ringjump
