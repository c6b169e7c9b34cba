// The command line's shared parts: the options several subcommands take.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>

#include "commands.hpp"

namespace ringjump::commands {

// --resample, --units, --smooth: how a file of coordinates is taken (every command that takes one).
void add_outline_options(CLI::App& command, SceneRequest& scene);

// Constants a user may override, in the paper's units (k_bend, b_bend at N = 64), over a
// constants file's.
struct ConstantOptions {
    std::optional<double> k_bend, b_bend, k_ground, b_ground, mu_static, mu_kinetic;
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

}  // namespace ringjump::commands
