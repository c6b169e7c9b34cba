// The ring a user describes (size, mass, rigidity or the strip's material and section, thickness,
// yield), read from flags, files and Python, and applied over the paper's ring.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>

namespace ringjump {

// Every part optional: what is not given stays as it was (the paper's ring by default). The
// rigidity is either flexural_rigidity_Nm2 or Young's modulus with the strip's width and
// thickness (R_flex = E w t^3 / 12); the yield either a strain or a stress (strain = stress / E,
// so a stress needs the modulus). The thickness is the strip's in every case: it sets the surface
// strain |kappa| t / 2 and the gap at which the strip meets itself.
struct RingDescription {
    std::optional<double> diameter_m;
    std::optional<double> mass_kg;
    std::optional<double> flexural_rigidity_Nm2;
    std::optional<double> youngs_modulus_Pa;
    std::optional<double> width_m;
    std::optional<double> thickness_m;
    std::optional<double> yield_strain;
    std::optional<double> yield_stress_Pa;
    // A non-uniform ring (model.hpp): stretches unlike the strip, and point masses. Given, they
    // replace the ring's below (an empty list makes it uniform again).
    std::optional<std::vector<RingSegment>> segments;
    std::optional<std::vector<PointPayload>> payloads;

    [[nodiscard]] bool empty() const;
};

// The paper's ring, 100 mm, 4.6 g, R_flex 6.95e-4 N m^2, a 0.15 mm strip yielding at 6.8e-3: the
// default, and the preset "paper".
RingDescription paper_ring();
// The ring preset `name` ("paper"); InputError listing the presets otherwise.
RingDescription ring_preset(const std::string& name);
const std::vector<std::string>& ring_preset_names();

// `over`'s parts where it has them, else `under`'s (a file's section under the command line's).
// A rigidity given either way in `over` replaces both of `under`'s ways (and likewise the yield),
// so `--flexural-rigidity` on the command line overrides a file's modulus, width and thickness.
RingDescription ring_over(const RingDescription& under, const RingDescription& over);

// `base` with the description applied; InputError naming `where` for a description that is
// incomplete (a modulus without width and thickness, a yield stress without a modulus), says a
// thing twice (the rigidity both ways), or is not physical.
PhysicalConstants apply_ring(const RingDescription& ring, PhysicalConstants base,
                             const std::string& where);

// A "ring" section: {"preset": "paper", "diameter_m": 0.15, "mass_kg": 0.0069,
// "flexural_rigidity_Nm2": ..., "youngs_modulus_Pa": ..., "width_m": ..., "thickness_m": ...,
// "yield_strain": ..., "yield_stress_Pa": ..., "description": "...",
// "segments": [{"from": 0.2, "to": 0.3, "rigidity_factor": 5, "damping_factor": 1,
// "mass_factor": 3}], "payloads": [{"at": 0.5, "mass_kg": 0.002}]}, read strictly; the preset
// first, the other keys over it. `where` names the source (the file and the section's path).
// mass_kg is then the uniform strip's; segments scale it over their arcs, payloads add to it.
RingDescription parse_ring(const nlohmann::json& section, const std::string& where);
// Refuses a ring's key (diameter_m, payloads, ...) at the top of a file (a shape, problem,
// constants or data file, or a ring file with a "ring" section): it would be ignored there, so
// the message says it belongs in "ring".
void refuse_ring_keys_at_top(const nlohmann::json& document, const std::string& where);
// --ring NAME|FILE.json: a preset by name, or a file that is one ring section or holds one under
// "ring" (a problem or shape file's).
RingDescription read_ring_argument(const std::string& name_or_path);

// The given parts as a "ring" section (parse_ring reads it back).
nlohmann::ordered_json ring_json(const RingDescription& ring);
// The ring of constants as a description: diameter, mass, rigidity, thickness, yield strain.
RingDescription ring_of(const PhysicalConstants& constants);

// The ring of a run's constants as a "ring" section (diameter, mass, rigidity, thickness,
// yield strain), for the files a run writes; whether it is the paper's ring.
nlohmann::ordered_json ring_section(const PhysicalConstants& constants);
bool is_paper_ring(const PhysicalConstants& constants);

}  // namespace ringjump
