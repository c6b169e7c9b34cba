// Drawing figures: the matplotlib scripts of tools/, run with Debian's python3. They sit in
// share/ringjump/ beside the program: ../share/ringjump/ from an installed bin/ringjump (also in
// a pip-installed venv), share/ringjump/ in the build folder (CMakeLists.txt copies them there).

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <ringjump/sim/model/errors.hpp>

#include "commands.hpp"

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

std::filesystem::path script_path(const std::string& script) {
    namespace fs = std::filesystem;
    std::error_code error;
    const fs::path program = fs::read_symlink("/proc/self/exe", error);
    if (error) throw IoError("the figure script " + script + " cannot be found: /proc/self/exe: " +
                             error.message());
    const fs::path dir = program.parent_path();
    for (const fs::path& candidate : {dir / ".." / "share" / "ringjump" / script,
                                      dir / "share" / "ringjump" / script})
        if (fs::exists(candidate, error)) return candidate.lexically_normal();
    throw IoError("the figure script " + script + " is not beside the program (" +
                  (dir / ".." / "share" / "ringjump").lexically_normal().string() +
                  "): reinstall ringjump");
}

void draw_figure(const std::string& script, const std::vector<std::string>& arguments) {
    // Debian's python3 has matplotlib; a python3 earlier on PATH (pyenv, venv) may not.
    const std::string python =
        std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    std::string command = python + " " + quoted(script_path(script).string());
    for (const std::string& a : arguments) command.append(" ").append(quoted(a));
    if (std::system(command.c_str()) != 0)
        throw IoError("the figure could not be drawn (" + command +
                                 "): is Debian's python3-matplotlib installed? (tools/setup)");
}

}  // namespace ringjump::commands
