// Drawing figures: the matplotlib scripts in tools/, run with Debian's python3.

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "commands.hpp"
#include "errors.hpp"

namespace ringjump::commands {

namespace {

std::string quoted(const std::string& s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'')
            out.append("'\\''");  // close, an escaped quote, reopen
        else
            out.push_back(c);
    }
    out.push_back('\'');
    return out;
}

}  // namespace

void draw_figure(const std::string& script, const std::vector<std::string>& arguments) {
    // Debian's python3 has matplotlib; a python3 earlier on PATH (pyenv, venv) may not.
    const std::string python =
        std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    std::string command = python + " " + quoted(std::string(RINGJUMP_SOURCE_DIR) + "/tools/" + script);
    for (const std::string& a : arguments) command.append(" ").append(quoted(a));
    if (std::system(command.c_str()) != 0)
        throw IoError("the figure could not be drawn (" + command +
                                 "): is Debian's python3-matplotlib installed? (tools/setup)");
}

}  // namespace ringjump::commands
