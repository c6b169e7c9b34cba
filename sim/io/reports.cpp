#include <ringjump/sim/io/reports.hpp>

#include <cmath>
#include <iomanip>
#include <sstream>

#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

bool conversion_reported(const Outcome& r) { return r.stored_energy_J >= kMinStoredEnergy_J; }

nlohmann::ordered_json outcome_json(const Outcome& r) {
    using Json = nlohmann::ordered_json;
    Json j;
    j["status"] = r.status == RunStatus::ok ? "ok" : "unstable";
    j["apex_height_m"] = r.apex_height_m;
    j["apex_time_s"] = r.apex_time_s;
    j["start_height_m"] = r.start_height_m;
    j["took_off"] = r.took_off;
    j["takeoff_time_s"] = r.took_off ? Json(r.takeoff_time_s) : Json(nullptr);
    j["horizontal_displacement_m"] = r.horizontal_displacement_m;
    j["takeoff_angle_deg"] = r.took_off ? Json(r.takeoff_angle_deg) : Json(nullptr);
    j["takeoff_spin_rad_per_s"] = r.took_off ? Json(r.takeoff_spin_rad_per_s) : Json(nullptr);
    j["conversion"] = conversion_reported(r) ? Json(r.conversion) : Json(nullptr);
    j["conversion_paper"] = conversion_reported(r) ? Json(r.conversion_paper) : Json(nullptr);
    j["stored_energy_J"] = r.stored_energy_J;
    j["ring_mass_kg"] = r.ring_mass_kg;
    j["uniform_ring"] = r.uniform_ring;
    j["ground_impulse_Ns"] = r.ground_impulse_Ns;
    j["peak_ground_force_N"] = r.peak_ground_force_N;
    j["min_self_clearance_m"] =
        std::isfinite(r.min_self_clearance_m) ? Json(r.min_self_clearance_m) : Json(nullptr);
    j["self_contact"] = r.self_contact;
    j["steps"] = r.steps;
    j["look_ahead_steps"] = r.look_ahead_steps;
    j["dt_s"] = r.dt_s;
    j["integrator"] = r.integrator;
    j["particles"] = r.particles;
    j["simulated_time_s"] = r.simulated_time_s;
    j["wall_time_s"] = r.wall_time_s;
    j["energy_residual"] = r.energy_residual;
    j["energy_error"] = r.energy_error;
    j["max_energy_residual"] = r.max_energy_residual;
    j["max_edge_strain"] = r.max_edge_strain;
    j["constraint_work_J"] = r.constraint_work_J;
    j["stop_reason"] = r.stop_reason;
    j["solver"] = {{"rounds", r.solver.rounds},
                   {"factorisations", r.solver.factorisations},
                   {"capped_switches", r.solver.capped},
                   {"contacts_left_pulling", r.solver.left_pulling},
                   {"steps_at_round_limit", r.solver.round_limit}};
    j["dissipated_J"] = {{"bending_damper", r.dissipated.bending_damper_J},
                         {"ground_damper", r.dissipated.ground_damper_J},
                         {"friction", r.dissipated.friction_J},
                         {"self_contact", r.dissipated.self_contact_J}};
    j["final_energy_J"] = {{"kinetic", r.final_energy.kinetic_J},
                           {"bending", r.final_energy.bending_J},
                           {"gravitational", r.final_energy.gravitational_J},
                           {"ground_spring", r.final_energy.ground_spring_J},
                           {"self_contact_spring", r.final_energy.self_contact_spring_J}};
    return j;
}

void write_recording(const std::string& directory, const Recording& recording) {
    std::ostringstream series;
    series << std::setprecision(12)
           << "time_s,cog_height_m,cog_velocity_m_per_s,normal_force_N,impulse_Ns,contacts,"
              "kinetic_J,bending_J,gravitational_J,ground_spring_J,bending_damper_J,"
              "ground_damper_J,friction_J,energy_residual,self_contact_spring_J,"
              "self_contact_damper_J\n";
    for (const SeriesRow& r : recording.series)
        series << r.time_s << ',' << r.cog_height_m << ',' << r.cog_velocity_m_per_s << ','
               << r.normal_force_N << ',' << r.impulse_Ns << ',' << r.contacts << ','
               << r.energy.kinetic_J << ',' << r.energy.bending_J << ','
               << r.energy.gravitational_J << ',' << r.energy.ground_spring_J << ','
               << r.dissipated.bending_damper_J << ',' << r.dissipated.ground_damper_J << ','
               << r.dissipated.friction_J << ',' << r.energy_residual << ','
               << r.energy.self_contact_spring_J << ',' << r.dissipated.self_contact_J << '\n';
    write_file_atomically(directory + "/series.csv", series.str());
    series.str({});
    std::ostringstream frames;
    frames << std::setprecision(12) << "frame,time_s,particle,x_m,y_m\n";
    for (std::size_t f = 0; f < recording.frames.size(); ++f)
        for (int j = 0; j < recording.frames[f].cols(); ++j)
            frames << f << ',' << recording.frame_times_s[f] << ',' << j << ','
                   << recording.frames[f](0, j) << ',' << recording.frames[f](1, j) << '\n';
    write_file_atomically(directory + "/frames.csv", frames.str());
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

nlohmann::ordered_json resample_json(const ResampleReport& r) {
    return {{"points_in", r.points_in},
            {"points_used", r.points_used},
            {"particles", r.particles},
            {"direction", r.turned_round ? "clockwise, turned round" : "counterclockwise"},
            {"smooth_m", r.smooth_m},
            {"perimeter_m", r.perimeter_m},
            {"scale", r.scale},
            {"max_distance_m", r.max_distance_m},
            {"stored_energy_J", r.stored_energy_J},
            {"notes", r.notes}};
}

}  // namespace ringjump
