// Constants files: model constants saved by `calibrate --save` (with the fitted shape widths and
// the fit's posterior) or written by hand, read strictly and applied under explicit flags.
#pragma once

#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>

namespace ringjump {

// The fit's uncertainty: a Gaussian in ln p about the file's values (the coordinates Ceres fits
// in), over constants (constant_names()) and shape widths (SHAPE.width).
struct Posterior {
    std::vector<std::string> parameters;
    Eigen::MatrixXd covariance_log;  // of ln p, in `parameters` order
};

// {"constants": {"b_bend": 4.4e-5, ...}, "shapes": {"dish": {"width": 0.067}},
//  "posterior": {"parameters": [...], "covariance_log": [[...]]}, "made_by": "...",
//  "description": "...", "fit": {...}}: every part optional but "constants"; a hand-written file
// may hold just {"constants": {"b_bend": 3e-5}}. The constants are in the paper's units
// (k_bend, b_bend at N = 64), as on the command line.
struct ConstantsFile {
    std::string source;                            // the path, for messages and reports
    std::string made_by;
    std::map<std::string, double> constants;       // by name; the others stay as they were
    RingDescription ring;                          // the ring the constants are for ("ring")
    std::map<std::string, double> shape_widths;    // "dish" -> dent width (fraction of L)
    std::optional<Posterior> posterior;
    nlohmann::json fit;                            // where the values came from (kept, not read)
};

// Reads strictly: an unknown key, an unknown constant, a non-physical value, a covariance that is
// not a symmetric positive semi-definite matrix of the posterior's size, a posterior parameter
// the file gives no value for: InputError naming the file and the key.
ConstantsFile read_constants_file(const std::string& path);
ConstantsFile parse_constants_file(const nlohmann::json& document, const std::string& where);
nlohmann::ordered_json constants_file_json(const ConstantsFile& file);

// `base` with the file's ring and constants set (the caller then sets explicit flags over them).
PhysicalConstants apply_constants(const ConstantsFile& file, PhysicalConstants base = {});
// The constants a run uses, each source over the one before: the paper's; the constants file's
// at `path` (none when empty), its ring and constants; the ring of the run's problem file
// (`problem_ring`, its "ring" section) under the ring given on the command line or in Python
// (`given_ring`: --ring, --diameter, ...); `overrides` by constant name (explicit flags,
// keywords). `k_bend` among the overrides is a flexural rigidity on the paper's particle, so it
// replaces the problem's rigidity, and giving it beside a given rigidity is an error. Also the
// file's fitted dent widths, for SceneRequest::shape_widths. InputError for a bad file, an
// incomplete ring or a non-physical result.
struct ChosenConstants {
    PhysicalConstants physical;
    std::map<std::string, double> shape_widths;
};
ChosenConstants choose_constants(const std::string& path, const std::map<std::string, double>& overrides = {},
                                 const RingDescription& problem_ring = {},
                                 const RingDescription& given_ring = {});

// The value of a posterior parameter in the file (a constant or SHAPE.width).
double file_value(const ConstantsFile& file, const std::string& parameter);
// "SHAPE.width" -> {"SHAPE", true}; anything else {"", false}.
std::pair<std::string, bool> width_parameter(const std::string& parameter);

}  // namespace ringjump
