// Sensitivity studies of a jump: one-at-a-time sweeps, local elasticities, Morris and Sobol, over
// physical constants, shape parameters and the numerics (dt, N); sharded runs and their merge;
// SALib's problem dicts and design files, so that SALib's sampler and analyser work with them.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/model.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/run/simulate.hpp>

namespace ringjump::optim {

// One studied parameter: a constant (k_bend, b_bend per particle at N = 64; k_ground, b_ground,
// mu_static, mu_kinetic), a number of the shape's profile (cosines[i], bumps[i].width, ...),
// or a numerical one (dt_s, particles).
struct StudyParameter {
    std::string name;
    double lower = 0, upper = 0;
    bool log_scale = false;
};

struct Study {
    std::string name, description;
    std::string shape = "dish";  // preset or shape problem file
    std::optional<int> level;    // or the file's/an energy
    std::optional<double> stored_energy_J;
    int particles = 64;
    // none: each point's own default step (default_time_step), which follows its damping
    std::optional<double> dt_s;
    std::string method = "sweep";  // sweep, local, morris, sobol
    std::vector<StudyParameter> parameters;
    int points = 9;          // sweep: grid points per parameter
    std::vector<double> relative_steps = {0.01, 0.05};  // local: central steps in ln p
    int trajectories = 20, levels = 4;  // morris
    int base_samples = 256;  // sobol: N of the Saltelli design (rows N (2k + 2), or N (k + 2))
    bool second_order = true;  // sobol: the BA rows and S2 (SALib's calc_second_order)
    int bootstrap = 200;
    std::uint64_t seed = 1;
    // "design": the rows of a design made elsewhere (SALib's sampler, saved by numpy.savetxt),
    // sobol and morris only; their count sets base_samples or trajectories. The path is kept
    // absolute (in `document` too), so that merge finds the same file from any folder.
    std::string design_file;
    Eigen::MatrixXd imported_design;  // its rows, physical values
    // "constants": a constants file (calibrate --save) for the nominal point, its path kept
    // absolute as the design's; a parameter may then take its range from the file's posterior
    // ({"name": "b_bend", "sigmas": 2}: ln p within +-2 standard deviations, log scale).
    std::string constants_file;
    PhysicalConstants constants;  // the nominal constants: the paper's, or the file's
    nlohmann::json document;     // as read (the design's path made absolute)
    ShapeProblem shape_problem;  // `shape`, read once
};

// Reads a study file (or an embedded problems/study-*.json by name); InputError saying where.
// The parameters come as "parameters" ([{"name", "lower", "upper", "log"}, ...]) or as SALib's
// problem dict, "problem": {"num_vars", "names", "bounds"} (uniform; no groups), not both.
// `constants_file` (--constants) sets the study's "constants" (InputError if it has one).
// `given_ring` (the command line's --ring, --diameter, ...) over the study's "ring" section, over
// its constants file's.
Study load_study(const std::string& name_or_path, const std::string& constants_file = "",
                 const RingDescription& given_ring = {});
Study parse_study(const nlohmann::json& document, const std::string& where,
                  const RingDescription& given_ring = {});

// What one run of the study gives.
struct StudyOutputs {
    bool ok = false;
    std::string failure;  // why not (invalid shape, unstable run)
    double apex_height_m = 0, conversion = 0, takeoff_time_s = 0, peak_ground_force_N = 0,
           ground_impulse_Ns = 0;
};

// The study's design: row r holds the parameter values of run r (physical units), in an order
// fixed by the study alone (and its "design" file, if any), so that any subset of rows can be run
// anywhere. Sobol and Morris rows are in SALib's order (see saltelli_design, morris_design).
Eigen::MatrixXd study_design(const Study& study);
// The base values (the scene's own) of the parameters.
Eigen::VectorXd base_values(const Study& study);
StudyOutputs run_point(const Study& study, const Eigen::VectorXd& values);

struct StudyRow {
    long index = 0;
    Eigen::VectorXd values;
    StudyOutputs outputs;
};
// Runs the rows of shard `shard` of `shards` (rows r with r % shards == shard), in parallel over
// the MPI ranks and their OpenMP threads (batch.hpp), with a progress bar on stderr when asked
// (rank 0's runs). The same numbers on any thread or rank count.
std::vector<StudyRow> run_shard(const Study& study, int shard, int shards, bool progress);

// Writes rows (whole, by rename) with the study, its design's size and the part I/N they are
// (shard of shards; shards 0, and the first form: no part named, merge then checks the rows
// against the design only).
void write_rows(const std::string& path, const Study& study, const std::vector<StudyRow>& rows);
void write_rows(const std::string& path, const Study& study, const std::vector<StudyRow>& rows,
                int shard, int shards);
// Design files in SALib's layout, as numpy.savetxt writes them: one row per run, the parameters'
// physical values separated by spaces at full precision, after a '# ' line of the names.
void write_design_file(const std::string& path, const std::vector<std::string>& names,
                       const Eigen::MatrixXd& design);
// Reads one (blank lines and comments from a '#' on skipped, as numpy.loadtxt does); InputError
// naming the file and line unless every row holds lower.size() finite numbers, each within
// [lower, upper]. Given `names`, a first line that is a names line (a comment of one word per
// parameter, or one naming any of them) must name them, in order: a design made for other
// parameters, or with its columns swapped, is refused, not run.
Eigen::MatrixXd read_design_file(const std::string& path, const Eigen::VectorXd& lower,
                                 const Eigen::VectorXd& upper, const std::vector<std::string>& names = {});

// Checks that the study's scene can run at its base values (the model, the shape at its
// energy): InputError naming the study, before any run is made.
void validate_scene(const Study& study);
// Reads shard files and joins them into `study` and its rows; InputError unless they are of the
// same study and together hold every row exactly once, each row of its file's part, with the
// header, the design's values and finite outputs (a cut or edited file names its line).
std::vector<StudyRow> merge_rows(const std::vector<std::string>& paths, Study& study);

// The analysis of a complete set of rows, as JSON (the indices with their intervals, the sweeps,
// the elasticities, the correlation of peak force and height across the runs).
nlohmann::json analyse(const Study& study, const std::vector<StudyRow>& rows);
// A study none of whose runs gave a height has nothing to analyse (its statistics would be made
// up): UnstableError when every run went unstable, else InputError (the ranges or the scene are
// at fault), naming the first failure. Rows with some height pass.
void require_some_run(const std::vector<StudyRow>& rows, const std::string& what);

}  // namespace ringjump::optim
