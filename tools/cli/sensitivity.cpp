// `ringjump sensitivity` and `ringjump merge`: a study's runs (all, or one shard of them), the
// merge of shards, and the analysis with its CSV, JSON and figure.

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/optim/sensitivity/sensitivity.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

using namespace ringjump::optim;

// "I/N" exactly: two whole numbers and nothing else ("1/3abc" and "1/3.5" are refused).
void parse_shard(const std::string& text, int& shard, int& shards) {
    const auto slash = text.find('/');
    auto whole = [](const std::string& part, int& value) {
        if (part.empty() || part.size() > 9 || part.find_first_not_of("0123456789") != std::string::npos)
            return false;
        value = std::stoi(part);
        return true;
    };
    int i = 0, n = 0;
    if (slash == std::string::npos || !whole(text.substr(0, slash), i) || !whole(text.substr(slash + 1), n))
        throw InputError("--shard '" + text + "': expected I/N, for example 2/8");
    if (n < 1 || i < 1 || i > n)
        throw InputError("--shard '" + text + "': expected I/N with 1 <= I <= N");
    shard = i - 1;
    shards = n;
}

void print_summary(const Study& study, const nlohmann::json& a) {
    std::printf("study        %s (%s of the apex height, %s): %s\n", study.name.c_str(),
                study.method.c_str(), study.shape.c_str(), study.description.c_str());
    std::printf("runs         %zu, %zu failed\n", a["runs"].get<std::size_t>(), a["failed_runs"].size());
    const auto& names = a["parameters"];
    if (study.method == "local")
        for (const auto& step : a["elasticities"]) {
            std::printf("elasticity d ln h / d ln p at relative step %g:\n", step["relative_step"].get<double>());
            for (const auto& n : names)
                std::printf("  %-16s %+.4f\n", n.get<std::string>().c_str(), step["elasticity"][n.get<std::string>()].get<double>());
        }
    if (study.method == "sobol") {
        std::printf("  parameter          S1 [95 %% interval]          ST [95 %% interval]\n");
        for (std::size_t i = 0; i < names.size(); ++i)
            std::printf("  %-16s %6.3f [%6.3f, %6.3f]   %6.3f [%6.3f, %6.3f]\n", names[i].get<std::string>().c_str(),
                        a["S1"][i].get<double>(), a["S1_low"][i].get<double>(), a["S1_high"][i].get<double>(),
                        a["ST"][i].get<double>(), a["ST_low"][i].get<double>(), a["ST_high"][i].get<double>());
        // Second order, as SALib prints it: each pair once, with its half-width.
        if (a.contains("S2")) {
            std::printf("  pair                               S2 +- S2_conf\n");
            for (std::size_t i = 0; i < names.size(); ++i)
                for (std::size_t l = i + 1; l < names.size(); ++l) {
                    const auto& conf = a["S2_conf"][i][l];  // null with fewer than 2 resamples
                    std::printf("  %-16s %-16s %6.3f +- %.3f\n", names[i].get<std::string>().c_str(),
                                names[l].get<std::string>().c_str(), a["S2"][i][l].get<double>(),
                                conf.is_null() ? NAN : conf.get<double>());
                }
        }
    }
    if (study.method == "morris") {
        std::printf("  parameter          mu* [mm]   mu*_conf [mm]   sigma [mm]\n");
        auto mm = [](const nlohmann::json& v) { return v.is_null() ? NAN : v.get<double>() * 1e3; };
        for (std::size_t i = 0; i < names.size(); ++i)
            std::printf("  %-16s %9.2f  %13.2f  %11.2f\n", names[i].get<std::string>().c_str(),
                        mm(a["mu_star"][i]), mm(a["mu_star_conf"][i]), mm(a["sigma"][i]));
    }
    if (study.method == "sweep")
        for (const auto& s : a["sweeps"]) {
            std::printf("sweep of %s: apex [mm]", s["parameter"].get<std::string>().c_str());
            for (const auto& h : s["apex_height_m"])
                if (h.is_null()) std::printf(" -"); else std::printf(" %.1f", h.get<double>() * 1e3);
            std::printf("; peak force vs height correlation %+.2f\n", s["peak_force_height_correlation"].get<double>());
        }
    std::printf("peak ground force against apex height across the runs: correlation %+.2f\n",
                a["peak_force_height_correlation"].get<double>());
}

int finish(const Study& study, const std::vector<StudyRow>& rows, const std::string& dir, bool json) {
    const std::string base = dir + "/" + study.name;
    require_some_run(rows, study.name);
    const nlohmann::json analysis = analyse(study, rows);
    if (!batch::is_root()) return 0;  // rank 0 writes every output
    write_rows(base + ".csv", study, rows);
    write_file_atomically(base + ".json", analysis.dump(2) + "\n");
    draw_figure("plot_sensitivity.py", {base + ".json", base + ".png"});
    if (json) std::cout << analysis.dump(2) << "\n";
    else print_summary(study, analysis);
    return 0;
}

}  // namespace

int sensitivity(const SensitivityOptions& o) {
    if (o.threads < 0) throw InputError("--threads " + std::to_string(o.threads) + ": must be 0 (all cores) or more");
    int shard = 0, shards = 1;
    if (!o.shard.empty()) parse_shard(o.shard, shard, shards);
    const Study study = load_study(o.study, o.constants.file, o.constants.ring);
    validate_scene(study);
    if (!o.export_design.empty()) {
        // For SALib's analysers, or for runs elsewhere: the rows as the study would run them.
        std::vector<std::string> names;
        for (const StudyParameter& p : study.parameters) names.push_back(p.name);
        const Eigen::MatrixXd design = study_design(study);
        if (!batch::is_root()) return 0;
        write_design_file(o.export_design, names, design);
        std::cout << "sensitivity: wrote the " << design.rows() << " rows of the design of " << study.name
                  << " to " << o.export_design << "\n";
        return 0;
    }
    if (batch::is_root()) prepare_output_folder(o.results_dir, "--results");
    if (o.threads > 0) omp_set_num_threads(capped_threads(o.threads));
    // With MPI, the runs of this shard are spread over the ranks.
    const std::vector<StudyRow> rows = run_shard(study, shard, shards, !o.quiet);
    if (shards > 1) {
        if (!batch::is_root()) return 0;
        const std::string path = o.results_dir + "/" + study.name + ".shard-" + std::to_string(shard + 1) +
                                 "-of-" + std::to_string(shards) + ".csv";
        write_rows(path, study, rows, shard, shards);
        std::cout << "sensitivity: wrote " << rows.size() << " runs to " << path
                  << "; join the parts with: ringjump merge " << o.results_dir << "/" << study.name
                  << ".shard-*-of-" << shards << ".csv\n";
        return 0;
    }
    return finish(study, rows, o.results_dir, o.json);
}

int merge(const MergeOptions& o) {
    Study study;
    const std::vector<StudyRow> rows = merge_rows(o.files, study);
    prepare_output_folder(o.results_dir, "--results");
    return finish(study, rows, o.results_dir, o.json);
}

void setup_sensitivity(CLI::App& app) {
    auto o = std::make_shared<SensitivityOptions>();
    CLI::App* command = app.add_subcommand(
        "sensitivity", "a sensitivity study of the apex height: sweeps, elasticities, Morris, Sobol");
    const auto ring = add_constants_file_and_ring(*command, o->constants.file);
    command->add_option("--study", o->study, "study file, or an embedded problems/study-*.json name")
        ->required();
    command->add_option("--shard", o->shard, "I/N: run part I of N and write it (join with merge)");
    command->add_option("--export-design", o->export_design,
                        "write the study's design to FILE (SALib's row order, numpy.savetxt's text) "
                        "and run nothing");
    command->add_option("--results", o->results_dir, "output folder")->capture_default_str();
    command->add_option("--threads", o->threads, "OpenMP threads (0: all cores)");
    command->add_flag("--json", o->json, "print the analysis as JSON");
    command->add_flag("--quiet", o->quiet, "no progress bar");
    examples(*command, {"sensitivity --study study-dish-sweep",
                        "sensitivity --study study-dish-sobol --shard 1/4 --results shards",
                        "sensitivity --study study-dish-sobol --export-design dish-sobol.txt"});
    on_run(*command, [o, ring] {
        refuse_output_onto_inputs({"--export-design", o->export_design},
                                  {{"--study", o->study}, {"--ring", ring->ring}, {"--constants", o->constants.file}});
        o->constants.ring = ring->description();
        return sensitivity(*o);
    });
}

void setup_merge(CLI::App& app) {
    auto o = std::make_shared<MergeOptions>();
    CLI::App* command = app.add_subcommand("merge", "join the shards of a sensitivity study and analyse it");
    command->add_option("files", o->files, "the shard files (.csv)")->required();
    command->add_option("--results", o->results_dir, "output folder")->capture_default_str();
    command->add_flag("--json", o->json, "print the analysis as JSON");
    examples(*command, {"merge shards/study-dish-sobol.shard-*-of-4.csv --results study"});
    on_run(*command, [o] { return merge(*o); });
}

}  // namespace ringjump::commands
