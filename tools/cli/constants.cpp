// `ringjump constants`: the table of the constants a user sets (model.hpp, user_constants), as
// text or as the README's Markdown table.
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>

#include <ringjump/sim/model/model.hpp>

#include "commands.hpp"
#include "options.hpp"

namespace ringjump::commands {

namespace {

std::string readable(double value) {
    std::ostringstream out;
    out << std::setprecision(4) << value;
    return out.str();
}

int print_constants(bool markdown) {
    if (markdown) {
        std::cout << "| constant | flag | unit | default | valid | what it is |\n"
                  << "| --- | --- | --- | --- | --- | --- |\n";
        for (const UserConstant& row : user_constants())
            std::cout << "| `" << row.name << "` | `" << row.flag() << "` | " << (*row.unit ? row.unit : "-")
                      << " | " << readable(row.default_value()) << " | " << row.rule() << " | "
                      << row.description << " |\n";
        return 0;
    }
    for (const UserConstant& row : user_constants())
        std::cout << std::left << std::setw(12) << row.name << std::setw(14) << row.flag() << std::setw(12)
                  << (*row.unit ? row.unit : "-") << std::setw(10) << readable(row.default_value())
                  << std::setw(14) << row.rule() << row.description << "\n";
    return 0;
}

}  // namespace

void setup_constants(CLI::App& app) {
    auto markdown = std::make_shared<bool>(false);
    CLI::App* command = app.add_subcommand(
        "constants", "the constants a user sets: name, flag, unit, default, valid range (in files, "
                     "--constants and Python by the same names)");
    command->add_flag("--markdown", *markdown, "as the README's Markdown table");
    on_run(*command, [markdown] { return print_constants(*markdown); });
}

}  // namespace ringjump::commands
