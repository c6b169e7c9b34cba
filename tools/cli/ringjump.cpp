// The ringjump command line: the subcommands (each set up in its own file) and the exit codes.
// Exit codes: 0 success, 2 bad input, 3 a run went unstable, 4 an output that cannot be written,
// 1 an internal error (a bug), 130/143 interrupted (optimize, SIGINT/SIGTERM).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>
#include <string>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/version.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace {

using ringjump::InputError;
using namespace ringjump::commands;

// The error said once, by rank 0 (the other ranks' stderr is silenced). With several MPI ranks,
// an input or unstable error is met by every rank alike (each runs the same code on the same
// input, and a batch gives its items' errors to all), so each returns the code; an output error
// is rank 0's alone (it alone writes) and an internal one may be any rank's alone: those end
// every rank, or the others would wait for it in their next gather.
int report(int code, const std::string& what) {
    const bool alone = code == kExitOutput || code == kExitInternal;
    if (ringjump::batch::ranks() > 1 && alone) ringjump::batch::abort_all(code, what);
    std::cerr << "ringjump: error: " << what << "\n";
    return code;
}

// The commands whose batches spread over MPI ranks; any other would only run N times.
void check_ranks(const CLI::App& app) {
    if (ringjump::batch::ranks() <= 1) return;
    for (const char* name : {"optimize", "calibrate", "predict", "sensitivity"})
        if (app.got_subcommand(name)) return;
    throw InputError((app.get_subcommands().empty() ? std::string("ringjump")
                                                    : app.get_subcommands().front()->get_name()) +
                     ": runs on one process; only optimize, calibrate, predict and "
                     "sensitivity spread over MPI ranks (run it without mpirun or srun)");
}

}  // namespace

int main(int argc, char** argv) {
    const ringjump::batch::Session mpi(argc, argv);  // MPI when started by mpirun or srun
    CLI::App app{"ringjump: simulate, optimise and calibrate the jump of an elastic ring", "ringjump"};
    app.require_subcommand(0, 1);
    app.set_version_flag("--version", ringjump::provenance());
    app.footer("Examples:\n"
               "  ringjump optimize                          the main job: the best shape at level 3\n"
               "  ringjump simulate --shape dish --level 3   one of the paper's shapes\n"
               "  ringjump reproduce                         the paper's Tables I and II\n"
               "Run 'ringjump COMMAND --help' for a command's options.");
    setup_simulate(app);
    setup_reproduce(app);
    setup_fit_presets(app);
    setup_bench(app);
    setup_optimize(app);
    setup_calibrate(app);
    setup_render(app);
    setup_fit_threads(app);
    setup_sensitivity(app);
    setup_predict(app);
    setup_merge(app);
    setup_constants(app);
    // Runs after the parse, before the chosen subcommand's callback.
    app.parse_complete_callback([&app] { check_ranks(app); });

    if (argc == 1) {  // nothing asked: say what can be asked
        std::cout << app.help();
        return 0;
    }
    try {
        app.parse(argc, argv);  // and runs the chosen subcommand (its callback)
    } catch (const CLI::Success& e) {  // --help, --help-all, --version
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // CLI11's own words, said to be about the command line, with where to look.
        std::cerr << "ringjump: error: command line: " << e.what() << "\n"
                  << "Run 'ringjump --help' or 'ringjump SUBCOMMAND --help' for the options.\n";
        return kExitBadInput;
    } catch (const InputError& e) {
        return report(kExitBadInput, e.what());
    } catch (const ringjump::UnstableError& e) {
        return report(kExitUnstable, std::string("unstable: ") + e.what());
    } catch (const ringjump::IoError& e) {
        return report(kExitOutput, e.what());
    } catch (const std::filesystem::filesystem_error& e) {
        return report(kExitOutput, std::string("file system: ") + e.what());
    } catch (const nlohmann::json::exception& e) {
        // A reader let a JSON library error through: still the input's fault, said as such.
        return report(kExitBadInput, std::string("JSON input: ") + e.what());
    } catch (const std::bad_alloc&) {
        return report(kExitBadInput, "out of memory: the request is larger than this machine "
                                     "can hold (see the limits in the README)");
    } catch (const std::exception& e) {
        return report(kExitInternal, std::string("internal error (please report it): ") + e.what());
    }
    if (app.get_subcommands().empty()) std::cout << app.help();  // options of no command (none are): the help
    return exit_code();
}
