// Reads a user's input file whole, with the error every reader gives for a folder or a file
// that cannot be opened or read.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "errors.hpp"

namespace ringjump {

// The bytes of the file at `path`; `kind` ("JSON", "CSV") names what was expected, for the error.
inline std::string read_text_file(const std::string& path, const std::string& kind) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error))
        throw InputError("'" + path + "' is a folder, not a " + kind + " file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot open file '" + path + "'");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw InputError("cannot read file '" + path + "'");
    return text.str();
}

}  // namespace ringjump
