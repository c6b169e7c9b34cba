// The command line's shared parts: exit codes, the options several subcommands take, and callbacks.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>

#include "commands.hpp"

namespace ringjump::commands {

// The program's exit codes (ringjump.cpp says which is which).
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitUnstable = 3;
constexpr int kExitOutput = 4;

// The subcommand's callback runs the command and keeps its exit code for main (exit_code()).
void on_run(CLI::App& command, std::function<int()> run);
// The exit code of the subcommand that ran; 0 if none did.
int exit_code();

// A --seed as typed: a whole number from 0 to `max` (2^63 - 1 unless the seed's type is narrower),
// digits only; anything else is refused, never clamped or wrapped round (-1 is not 2^64 - 1).
CLI::Validator seed_range(std::uint64_t max = 9223372036854775807ULL);

// Two or three examples at the end of a command's --help.
void examples(CLI::App& command, std::initializer_list<const char*> lines);

// --constants FILE alone, for a command that takes no flag per constant.
void add_constants_file(CLI::App& command, std::string& file);

// --resample, --units, --smooth: how a file of coordinates is taken (every command that takes one).
void add_outline_options(CLI::App& command, SceneRequest& scene);

// --energy, --level, --particles and the outline's options: the scene of a command beyond simulate.
void add_scene_options(CLI::App& command, SceneRequest& scene);

// Constants a user may override, in the paper's units (k_bend, b_bend at N = 64), over a
// constants file's: a flag per row of the constants' table (model.hpp, user_constants).
struct ConstantOptions {
    std::map<std::string, std::optional<double>> given;  // by the row's name
    std::string file;

    void add_to(CLI::App& app);
    void add_file_to(CLI::App& app);
    [[nodiscard]] ConstantsChoice choice() const;
};

// The ring on the command line (ring.hpp): a preset or a ring file, and parts over it.
struct RingOptions {
    std::string ring;
    RingDescription parts;

    void add_to(CLI::App& app);
    // The command line's ring: InputError for a bad preset name or ring file.
    [[nodiscard]] RingDescription description() const;

private:
    std::vector<std::string> segments, payloads;
};

// --constants FILE, then the ring's options, kept for the callback (it sets the constants' ring).
std::shared_ptr<RingOptions> add_constants_file_and_ring(CLI::App& command, std::string& file);

// The constants and the ring of a command on one shape (simulate, fit-threads).
struct ModelOptions {
    ConstantOptions constants;
    RingOptions ring;

    void add_to(CLI::App& command);
    // The flags' ring over the shape file's own: InputError for a bad file or ring.
    [[nodiscard]] ConstantsChoice choice(const std::string& shape) const;
};

}  // namespace ringjump::commands
