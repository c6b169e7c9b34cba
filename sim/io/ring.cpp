#include <ringjump/sim/io/ring.hpp>

#include <cmath>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/io/embedded_problems.hpp>

namespace ringjump {

namespace {

using Field = std::optional<double> RingDescription::*;

// Each part: its key in files, its flag, the range a value must be in (wide: it catches a value
// in the wrong unit, 150 for a diameter in metres, not a ring that is merely unusual).
struct Part {
    Field field;
    const char* key;
    const char* flag;
    double low, high;
    const char* unit;
};

const Part kParts[] = {
    {&RingDescription::diameter_m, "diameter_m", "--diameter", 1e-3, 10, "m"},
    {&RingDescription::mass_kg, "mass_kg", "--mass", 1e-6, 1e3, "kg"},
    {&RingDescription::flexural_rigidity_Nm2, "flexural_rigidity_Nm2", "--flexural-rigidity", 1e-12, 1e6, "N m^2"},
    {&RingDescription::youngs_modulus_Pa, "youngs_modulus_Pa", "--youngs-modulus", 1e6, 1e13, "Pa"},
    {&RingDescription::width_m, "width_m", "--width", 1e-5, 1, "m"},
    {&RingDescription::thickness_m, "thickness_m", "--thickness", 1e-6, 0.1, "m"},
    {&RingDescription::yield_strain, "yield_strain", "--yield-strain", 1e-5, 0.5, "(a strain)"},
    {&RingDescription::yield_stress_Pa, "yield_stress_Pa", "--yield-stress", 1e4, 1e11, "Pa"},
};

std::string named(const Part& part) { return std::string(part.key) + " (" + part.flag + ")"; }

const Part& part_of(Field field) {
    for (const Part& part : kParts)
        if (part.field == field) return part;
    throw std::logic_error("ring: unknown part");
}

void check_range(const RingDescription& ring, const std::string& where) {
    for (const Part& part : kParts) {
        const std::optional<double>& value = ring.*part.field;
        if (!value) continue;
        if (!std::isfinite(*value) || !(*value >= part.low && *value <= part.high))
            throw InputError(where + ": " + named(part) + " = " + JsonReader::readable(*value) + " " + part.unit +
                             " is out of range: from " + JsonReader::readable(part.low) + " to " +
                             JsonReader::readable(part.high) + " " + part.unit +
                             " (SI units: metres, kilograms, pascals)");
    }
}

// "segments": [{"from": 0.2, "to": 0.3, "rigidity_factor": 5, ...}, ...], each key but from and
// to optional (a factor 1).
std::vector<RingSegment> read_segments(const JsonReader& read, const nlohmann::json& list) {
    read.array(list, "ring.segments");
    std::vector<RingSegment> segments;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string path = "ring.segments[" + std::to_string(i) + "]";
        const nlohmann::json& item = list[i];
        read.object(item, path);
        read.only_keys(item, path, {"from", "to", "rigidity_factor", "damping_factor", "mass_factor", "description"});
        RingSegment s;
        s.from = read.number(read.member(item, path, "from"), path + ".from");
        s.to = read.number(read.member(item, path, "to"), path + ".to");
        s.rigidity_factor = read.number(item, path, "rigidity_factor", 1.0);
        s.damping_factor = read.number(item, path, "damping_factor", 1.0);
        s.mass_factor = read.number(item, path, "mass_factor", 1.0);
        if (item.contains("description")) (void)read.text(item.at("description"), path + ".description");
        segments.push_back(s);
    }
    return segments;
}

// "payloads": [{"at": 0.5, "mass_kg": 0.002}, ...].
std::vector<PointPayload> read_payloads(const JsonReader& read, const nlohmann::json& list) {
    read.array(list, "ring.payloads");
    std::vector<PointPayload> payloads;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string path = "ring.payloads[" + std::to_string(i) + "]";
        const nlohmann::json& item = list[i];
        read.object(item, path);
        read.only_keys(item, path, {"at", "mass_kg", "description"});
        PointPayload p;
        p.at = read.number(read.member(item, path, "at"), path + ".at");
        p.mass_kg = read.number(read.member(item, path, "mass_kg"), path + ".mass_kg");
        if (item.contains("description")) (void)read.text(item.at("description"), path + ".description");
        payloads.push_back(p);
    }
    return payloads;
}

}  // namespace

bool RingDescription::empty() const {
    for (const Part& part : kParts)
        if (this->*part.field) return false;
    return !segments && !payloads;
}

RingDescription paper_ring() { return ring_of(PhysicalConstants{}); }

const std::vector<std::string>& ring_preset_names() {
    static const std::vector<std::string> names = {"paper"};
    return names;
}

RingDescription ring_preset(const std::string& name) {
    if (name == "paper") return paper_ring();
    throw InputError("unknown ring preset '" + name + "' (presets: paper; or a ring file, .json)");
}

RingDescription ring_over(const RingDescription& under, const RingDescription& over) {
    RingDescription ring = under;
    // A rigidity given one way replaces the other way's parts (not the thickness, which is the
    // strip's either way); a yield stress that loses its modulus so is turned into its strain.
    const bool rigidity_direct = over.flexural_rigidity_Nm2.has_value();
    const bool rigidity_by_material = over.youngs_modulus_Pa || over.width_m;
    if (rigidity_direct) {
        if (ring.yield_stress_Pa && ring.youngs_modulus_Pa && !over.yield_strain && !over.yield_stress_Pa) {
            ring.yield_strain = *ring.yield_stress_Pa / *ring.youngs_modulus_Pa;
            ring.yield_stress_Pa.reset();
        }
        ring.youngs_modulus_Pa.reset();
        ring.width_m.reset();
    }
    if (rigidity_by_material) ring.flexural_rigidity_Nm2.reset();
    if (over.yield_strain) ring.yield_stress_Pa.reset();
    if (over.yield_stress_Pa) ring.yield_strain.reset();
    for (const Part& part : kParts)
        if (over.*part.field) ring.*part.field = over.*part.field;
    if (over.segments) ring.segments = over.segments;
    if (over.payloads) ring.payloads = over.payloads;
    return ring;
}

PhysicalConstants apply_ring(const RingDescription& ring, PhysicalConstants base, const std::string& where) {
    check_range(ring, where);
    const bool by_material = ring.youngs_modulus_Pa || ring.width_m;
    if (ring.flexural_rigidity_Nm2 && by_material)
        throw InputError(where + ": the rigidity is given twice: give flexural_rigidity_Nm2 "
                         "(--flexural-rigidity), or youngs_modulus_Pa (--youngs-modulus) with "
                         "width_m (--width) and thickness_m (--thickness), not both");
    if (by_material) {
        for (Field needed : {&RingDescription::youngs_modulus_Pa, &RingDescription::width_m,
                             &RingDescription::thickness_m})
            if (!(ring.*needed))
                throw InputError(where + ": Young's modulus and the strip's width and thickness "
                                 "give the rigidity together (R_flex = E w t^3 / 12): " +
                                 named(part_of(needed)) + " is missing");
    }
    if (ring.yield_strain && ring.yield_stress_Pa)
        throw InputError(where + ": the yield is given twice: give yield_strain (--yield-strain) "
                         "or yield_stress_Pa (--yield-stress), not both");
    if (ring.yield_stress_Pa && !ring.youngs_modulus_Pa)
        throw InputError(where + ": yield_stress_Pa (--yield-stress) needs youngs_modulus_Pa "
                         "(--youngs-modulus): the strain is stress / E; or give yield_strain");

    if (ring.diameter_m) base.diameter_m = *ring.diameter_m;
    if (ring.mass_kg) base.mass_kg = *ring.mass_kg;
    if (ring.thickness_m) base.strip_thickness_m = *ring.thickness_m;
    if (ring.flexural_rigidity_Nm2) base.flexural_rigidity_Nm2 = *ring.flexural_rigidity_Nm2;
    if (by_material) {
        const double t = *ring.thickness_m;
        base.flexural_rigidity_Nm2 = *ring.youngs_modulus_Pa * *ring.width_m * t * t * t / 12.0;
    }
    if (ring.yield_strain) base.yield_strain = *ring.yield_strain;
    if (ring.yield_stress_Pa) base.yield_strain = *ring.yield_stress_Pa / *ring.youngs_modulus_Pa;
    if (ring.segments) base.segments = *ring.segments;
    if (ring.payloads) base.payloads = *ring.payloads;
    if (const std::string problem = base.validate(); !problem.empty())
        throw InputError(where + ": the ring is not physical: " + problem);
    return base;
}

RingDescription parse_ring(const nlohmann::json& section, const std::string& where) {
    const JsonReader read{where};
    read.object(section, "ring");
    RingDescription ring;
    for (const auto& [key, value] : section.items()) {
        if (key == "preset") {
            ring = ring_over(ring, ring_preset(read.text(value, "ring.preset")));
            continue;
        }
        if (key == "description") {
            (void)read.text(value, "ring.description");
            continue;
        }
        if (key == "segments" || key == "payloads") continue;  // read below
        const Part* part = nullptr;
        for (const Part& p : kParts)
            if (key == p.key) part = &p;
        if (!part) {
            std::string known = "preset, description, segments, payloads";
            for (const Part& p : kParts) known += std::string(", ") + p.key;
            read.fail("ring." + key, "unknown key (known here: " + known + ")");
        }
    }
    // The preset first, whichever order the keys are in; then the given parts over it.
    RingDescription given;
    for (const Part& part : kParts)
        if (section.contains(part.key))
            given.*part.field = read.number(section.at(part.key), std::string("ring.") + part.key);
    if (section.contains("segments")) given.segments = read_segments(read, section.at("segments"));
    if (section.contains("payloads")) given.payloads = read_payloads(read, section.at("payloads"));
    ring = ring_over(ring, given);
    (void)apply_ring(ring, PhysicalConstants{}, where + ": ring");  // out of range, incomplete, twice: said here
    return ring;
}

void refuse_ring_keys_at_top(const nlohmann::json& document, const std::string& where) {
    if (!document.is_object()) return;
    for (const auto& [key, value] : document.items()) {
        bool ring_key = key == "segments" || key == "payloads";
        for (const Part& part : kParts) ring_key = ring_key || key == part.key;
        if (ring_key)
            throw InputError(where + ": " + key + ": unknown key at the top of the file: a ring's key, it belongs "
                             "in the \"ring\" section");
    }
}

RingDescription read_ring_argument(const std::string& name_or_path) {
    for (const std::string& preset : ring_preset_names())
        if (name_or_path == preset) return ring_preset(preset);
    // The example rings of problems/ring-*.json, embedded, by name from any folder.
    if (name_or_path.rfind("ring-", 0) == 0)
        if (const char* text = embedded_problem_text(name_or_path))
            return parse_ring(parse_json_strict(text, name_or_path), name_or_path);
    if (name_or_path.size() < 5 || name_or_path.compare(name_or_path.size() - 5, 5, ".json") != 0)
        throw InputError("--ring " + name_or_path + ": not a ring preset (paper), an embedded ring "
                         "(ring-stainless-150mm, ring-paper-servo-battery) nor a ring file (.json)");
    // The file is a ring section, or holds one under "ring" (a problem or shape file's).
    const nlohmann::json file = read_json_file(name_or_path);
    if (file.is_object() && file.contains("ring")) {
        refuse_ring_keys_at_top(file, name_or_path);
        return parse_ring(file.at("ring"), name_or_path);
    }
    return parse_ring(file, name_or_path);
}

nlohmann::ordered_json ring_json(const RingDescription& ring) {
    nlohmann::ordered_json section = nlohmann::ordered_json::object();
    for (const Part& part : kParts)
        if (ring.*part.field) section[part.key] = *(ring.*part.field);
    if (ring.segments) {
        section["segments"] = nlohmann::ordered_json::array();
        for (const RingSegment& s : *ring.segments)
            section["segments"].push_back({{"from", s.from}, {"to", s.to}, {"rigidity_factor", s.rigidity_factor},
                                           {"damping_factor", s.damping_factor}, {"mass_factor", s.mass_factor}});
    }
    if (ring.payloads) {
        section["payloads"] = nlohmann::ordered_json::array();
        for (const PointPayload& p : *ring.payloads)
            section["payloads"].push_back({{"at", p.at}, {"mass_kg", p.mass_kg}});
    }
    return section;
}

RingDescription ring_of(const PhysicalConstants& constants) {
    RingDescription ring;
    ring.diameter_m = constants.diameter_m;
    ring.mass_kg = constants.mass_kg;
    ring.flexural_rigidity_Nm2 = constants.flexural_rigidity_Nm2;
    ring.thickness_m = constants.strip_thickness_m;
    ring.yield_strain = constants.yield_strain;
    if (!constants.segments.empty()) ring.segments = constants.segments;
    if (!constants.payloads.empty()) ring.payloads = constants.payloads;
    return ring;
}

nlohmann::ordered_json ring_section(const PhysicalConstants& constants) {
    return ring_json(ring_of(constants));
}

bool is_paper_ring(const PhysicalConstants& constants) {
    const PhysicalConstants paper;
    return constants.diameter_m == paper.diameter_m && constants.mass_kg == paper.mass_kg &&
           constants.flexural_rigidity_Nm2 == paper.flexural_rigidity_Nm2 &&
           constants.strip_thickness_m == paper.strip_thickness_m &&
           constants.yield_strain == paper.yield_strain && constants.uniform();
}

}  // namespace ringjump
