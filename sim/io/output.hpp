// Output files written whole (a temporary file beside, checked, then renamed over) and output
// paths checked before the work starts, so that no result is lost at the end of a long run.
#pragma once

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <ringjump/sim/model/errors.hpp>

namespace ringjump {

namespace detail {
inline std::string system_reason() { return errno ? std::string(": ") + std::strerror(errno) : ""; }

// Creates `dir` and its parents; IoError naming `what` when it cannot be made or is no folder.
inline void make_folder(const std::filesystem::path& dir, const std::string& what) {
    if (dir.empty()) return;
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error || !std::filesystem::is_directory(dir))
        throw IoError(what + ": cannot make the folder '" + dir.string() + "'" +
                      (error ? ": " + error.message() : ": a file of that name is in the way"));
}

// Proves `dir` writable by making and removing a file in it.
inline void probe_folder(const std::filesystem::path& dir, const std::string& what) {
    const std::filesystem::path probe =
        (dir.empty() ? std::filesystem::path(".") : dir) /
        (".ringjump-probe-" + std::to_string(::getpid()));
    errno = 0;
    {
        std::ofstream out(probe);
        if (!out) throw IoError(what + ": cannot write in '" + (dir.empty() ? "." : dir.string()) +
                                "'" + system_reason());
    }
    std::error_code ignored;
    std::filesystem::remove(probe, ignored);
}
}  // namespace detail

// Writes `content` to `path` whole: into PATH.part, checked, then renamed over PATH (a reader
// sees the old file or the new one, never half of one). Makes the parent folder. IoError.
inline void write_file_atomically(const std::string& path, const std::string& content) {
    const std::filesystem::path target(path);
    detail::make_folder(target.parent_path(), "'" + path + "'");
    const std::string temporary = path + ".part";
    errno = 0;
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw IoError("cannot write '" + temporary + "'" + detail::system_reason());
        out << content;
        out.flush();
        if (!out) {
            out.close();
            std::error_code ignored;
            std::filesystem::remove(temporary, ignored);
            throw IoError("cannot write '" + temporary + "' (disk full?)" + detail::system_reason());
        }
    }
    std::error_code error;
    std::filesystem::rename(temporary, target, error);
    if (error) {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw IoError("cannot rename '" + temporary + "' to '" + path + "': " + error.message());
    }
}

// Checks, before any work, that the file `path` (given as `option`, e.g. --trace) can be
// written: its folder made, the path not a folder, the folder writable. IoError naming both.
inline void prepare_output_file(const std::string& path, const std::string& option) {
    if (path.empty()) return;
    const std::string what = option + " '" + path + "'";
    const std::filesystem::path target(path);
    std::error_code error;
    if (std::filesystem::is_directory(target, error))
        throw IoError(what + ": is a folder; give a file name");
    detail::make_folder(target.parent_path(), what);
    detail::probe_folder(target.parent_path(), what);
}

// Checks, before any work, that the folder `dir` (given as `option`) can be made and written.
inline void prepare_output_folder(const std::string& dir, const std::string& option) {
    if (dir.empty()) return;
    const std::string what = option + " '" + dir + "'";
    detail::make_folder(dir, what);
    detail::probe_folder(dir, what);
}

}  // namespace ringjump
