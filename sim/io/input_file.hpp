// Reads a user's input file whole, with the error every reader gives for a folder or a file
// that cannot be opened or read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

// The bytes of the file at `path`; `kind` ("JSON", "CSV") names what was expected, for the error.
// Only a regular file of at most kMaxInputFileBytes is read: a device (/dev/zero), a pipe or a
// huge file would otherwise be read until memory runs out.
inline std::string read_text_file(const std::string& path, const std::string& kind) {
    namespace fs = std::filesystem;
    std::error_code error;
    const fs::file_status status = fs::status(path, error);
    if (fs::is_directory(status)) throw InputError("'" + path + "' is a folder, not a " + kind + " file");
    if (!fs::exists(status)) throw InputError("cannot open file '" + path + "': it does not exist");
    if (!fs::is_regular_file(status))
        throw InputError("'" + path + "' is not a regular file (a device or a pipe?), not a " + kind + " file");
    const auto size = fs::file_size(path, error);
    if (!error && size > static_cast<std::uintmax_t>(kMaxInputFileBytes))
        throw InputError("'" + path + "' is " + std::to_string(size >> 20) + " MiB, above the limit of " +
                         std::to_string(kMaxInputFileBytes >> 20) + " MiB for an input file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot open file '" + path + "'");
    // Read in one piece when the size is known (a traced outline of 1e6 points is 40 MB: a
    // stream copy takes most of a second), else through the stream.
    if (!error) {
        std::string text(static_cast<std::size_t>(size), '\0');
        in.read(text.data(), static_cast<std::streamsize>(size));
        if (in.bad()) throw InputError("cannot read file '" + path + "'");
        text.resize(static_cast<std::size_t>(in.gcount()));
        return text;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw InputError("cannot read file '" + path + "'");
    return text.str();
}

}  // namespace ringjump
