#include <ringjump/sim/forces/contact_law.hpp>

#include <algorithm>
#include <cmath>

#include <ringjump/sim/forces/ground.hpp>

namespace ringjump {

GroundLaw ground_law(const Model& model, double dt) {
    GroundLaw law;
    law.mass = model.particle_mass_kg;
    law.dt = dt;
    law.k = model.k_ground;
    law.b = model.b_ground;
    law.mu_static = model.constants.mu_static;
    law.mu_kinetic = model.constants.mu_kinetic;
    law.impulse_floor = 1e-12 * model.particle_mass_kg * model.constants.gravity_m_per_s2 * dt;
    return law;
}

ParticleContact begin_step(const GroundLaw& law, ContactMode mode, double slide_impulse,
                           double height_m, double vy_minus) {
    ParticleContact contact;
    contact.mode = mode;
    contact.slide_impulse = slide_impulse;
    contact.resting_impulse = (law.dt * law.k - law.b) * penetration(height_m);
    if (mode == ContactMode::free && height_m + law.dt * vy_minus < 0)
        contact.mode = ContactMode::stick;
    contact.slid = contact.mode == ContactMode::slide;
    return contact;
}

ContactResponse respond(const GroundLaw& law, const ParticleContact& contact, double height_m,
                        const Eigen::Vector2d& v_minus) {
    const double m = law.mass;
    if (contact.mode == ContactMode::free) return {Eigen::Vector2d::Constant(1.0 / m), v_minus};
    // The Voigt element's impulse P = dt k d0 + b (d1 - d0), with d1 = -(y + dt v+_y), is
    // contact_mass (-y / dt - v+_y) + resting_impulse as a function of v+_y: an added mass dt b
    // in y, with the spring and the present penetration on the right side.
    const double contact_mass = law.contact_mass();
    ContactResponse r;
    r.inverse_mass.y() = 1.0 / (m + contact_mass);
    r.target_velocity.y() =
        (m * v_minus.y() - contact_mass * height_m / law.dt + contact.resting_impulse) /
        (m + contact_mass);
    if (contact.mode == ContactMode::stick) {
        r.inverse_mass.x() = 1.0 / (m + GroundLaw::kGripMass * m);
        r.target_velocity.x() = v_minus.x() / (1 + GroundLaw::kGripMass);
    } else {
        r.inverse_mass.x() = 1.0 / m;
        r.target_velocity.x() = v_minus.x() + contact.slide_impulse / m;
    }
    return r;
}

Judgement judge(const GroundLaw& law, ParticleContact& contact, double height_m,
                const Eigen::Vector2d& v_minus, const Eigen::Vector2d& v_plus,
                const Eigen::Vector2d& chain) {
    const double margin = law.margin();
    const bool may_switch_contact = contact.on_off_switches < GroundLaw::kMaxSwitches;
    const bool may_switch_friction = contact.friction_switches < GroundLaw::kMaxSwitches;
    if (contact.mode == ContactMode::free) {
        const double depth_after = -(height_m + law.dt * v_plus.y());
        if (may_switch_contact &&
            law.contact_mass() * depth_after / law.dt + contact.resting_impulse > margin) {
            // It would press: in contact, sliding if it slid already in this step.
            contact.mode = contact.slid ? ContactMode::slide : ContactMode::stick;
            ++contact.on_off_switches;
            return Judgement::switched;
        }
        return Judgement::holds;
    }
    const Eigen::Vector2d impulse = ground_impulse(law, v_minus, v_plus, chain);
    const double normal = impulse.y(), pressing = std::max(normal, 0.0);
    if (contact.mode == ContactMode::stick && may_switch_friction) {
        // Friction first: a particle held with a grip it cannot have slides, and only then is
        // its contact judged (being held can be what lifts it).
        const double needed = impulse.x();
        if (std::abs(needed) > law.mu_static * pressing + margin) {
            contact.mode = ContactMode::slide;
            contact.slid = true;
            contact.slide_impulse = std::copysign(law.mu_kinetic * pressing, needed);
            ++contact.friction_switches;
            return Judgement::switched;
        }
    }
    if (normal < -margin && may_switch_contact) {  // the element would pull: it lets go
        contact.mode = ContactMode::free;
        ++contact.on_off_switches;
        return Judgement::switched;
    }
    if (contact.mode != ContactMode::slide) return Judgement::holds;
    if (v_plus.x() * contact.slide_impulse >
            GroundLaw::kVelocityMargin * std::abs(contact.slide_impulse) &&
        may_switch_friction) {
        contact.mode = ContactMode::stick;  // friction would reverse the sliding: it holds
        ++contact.friction_switches;
        return Judgement::switched;
    }
    const double updated = std::copysign(law.mu_kinetic * pressing, contact.slide_impulse);
    // Moved: by more than the rounding of the impulse, relative and absolute (a contact at zero
    // force, which an undamped ground leaves, would otherwise move by 1e-23 round after round).
    const bool moved =
        std::abs(updated - contact.slide_impulse) > 1e-9 * std::abs(updated) + law.impulse_floor;
    contact.slide_impulse = updated;
    return moved ? Judgement::slide_impulse_moved : Judgement::holds;
}

}  // namespace ringjump
