// Output files and output paths checked before the work starts, so that no result is lost at
// the end of a long run and no input, device or link is destroyed by an output. What an output
// path may be (output_target below, the one place that decides):
//   - a regular file, or nothing: written whole (PATH.part beside, checked, then renamed over),
//     so a reader sees the old file or the new one, never half of one;
//   - a symlink: decided by what it points to; a regular file (or nothing, for a dangling link)
//     is written whole at the link's target, so the link stays and its target is replaced;
//   - a character device (/dev/null, /dev/full, a terminal) or a FIFO (a pipe, /dev/stdout into
//     one): written through, every write and the close checked, so a full device is an IoError
//     with the reason; a FIFO is opened without waiting, so one nobody reads is an IoError at
//     once, never a run that hangs at its end;
//   - a block device, a socket, a folder: refused with an IoError (never written over).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

// How an output is written: whole at `path` (a regular file or nothing there; a symlink's
// target resolved), or through to it (a character device or a FIFO).
struct OutputTarget {
    std::filesystem::path path;
    bool through = false;
};

// Where and how `path` is written (see the top of this file); IoError naming `what` for a kind
// that is refused or a path that cannot be looked at.
inline OutputTarget output_target(const std::string& path, const std::string& what) {
    namespace fs = std::filesystem;
    std::error_code error;
    // The kernel follows every link (also /proc's, as /dev/stdout's to a pipe).
    const fs::file_status status = fs::status(path, error);
    switch (status.type()) {
        case fs::file_type::regular:
        case fs::file_type::not_found: {
            // Written whole where the links lead: the last one is the file renamed over.
            fs::path at = path;
            for (int links = 0; fs::is_symlink(fs::symlink_status(at, error)); ++links) {
                if (links == 40) throw IoError(what + ": too many levels of symbolic links");
                const fs::path to = fs::read_symlink(at, error);
                if (error) throw IoError(what + ": cannot read the link: " + error.message());
                at = to.is_absolute() ? to : at.parent_path() / to;
            }
            return {at, false};
        }
        case fs::file_type::character:
        case fs::file_type::fifo: return {path, true};
        case fs::file_type::directory: throw IoError(what + ": is a folder; give a file name");
        case fs::file_type::block:
            throw IoError(what + ": is a block device (a disk); an output is never written over one");
        case fs::file_type::socket: throw IoError(what + ": is a socket, not a file to write");
        default:
            throw IoError(what + ": cannot be looked at" + (error ? ": " + error.message() : std::string()));
    }
}

namespace detail {
// Writes all of `content` to `fd`, checking every write; false with errno set when one fails.
// SIGPIPE is held for the calling thread, so a pipe whose reader left is EPIPE, not death.
inline bool write_all(int fd, const std::string& content) {
    sigset_t pipe_signal, before;
    sigemptyset(&pipe_signal);
    sigaddset(&pipe_signal, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_signal, &before);
    bool ok = true;
    for (std::size_t done = 0; ok && done < content.size();) {
        const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
        if (n > 0) done += static_cast<std::size_t>(n);
        else if (n < 0 && errno == EINTR) continue;
        else ok = false;
    }
    if (!ok && errno == EPIPE) {
        const int saved = errno;
        const timespec now{0, 0};
        sigtimedwait(&pipe_signal, nullptr, &now);  // the SIGPIPE held, taken away
        errno = saved;
    }
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
    return ok;
}

// Writes `content` through to the device or FIFO `path` (see output_target). IoError.
inline void write_through(const std::string& path, const std::string& content) {
    errno = 0;
    const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        throw IoError("cannot write '" + path + "'" +
                      (errno == ENXIO ? std::string(": no process is reading the FIFO") : system_reason()));
    // Opened without waiting; the writes may wait for a slow reader.
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    const bool written = write_all(fd, content);
    const int saved = errno;
    if (::close(fd) != 0 || !written) {
        if (!written) errno = saved;
        throw IoError("cannot write '" + path + "'" + system_reason());
    }
}
}  // namespace detail

// Writes `content` to `path`: whole (into PATH.part beside, checked, then renamed over), or
// through to a device or a FIFO, or refused, as the top of this file says. Makes the parent
// folder. IoError naming the path and the reason (a full disk: "No space left on device").
inline void write_file_atomically(const std::string& path, const std::string& content) {
    const OutputTarget target = output_target(path, "'" + path + "'");
    if (target.through) return detail::write_through(path, content);
    const std::string at = target.path.string();
    detail::make_folder(target.path.parent_path(), "'" + at + "'");
    const std::string temporary = at + ".part";
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);  // a leftover of a run that was stopped
    errno = 0;
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) throw IoError("cannot write '" + temporary + "'" + detail::system_reason());
    const bool written = detail::write_all(fd, content);
    const int saved = errno;
    if (::close(fd) != 0 || !written) {
        if (!written) errno = saved;
        const std::string reason = detail::system_reason();
        std::filesystem::remove(temporary, ignored);
        throw IoError("cannot write '" + temporary + "'" + reason);
    }
    std::error_code error;
    std::filesystem::rename(temporary, target.path, error);
    if (error) {
        std::filesystem::remove(temporary, ignored);
        throw IoError("cannot rename '" + temporary + "' to '" + at + "': " + error.message());
    }
}

// Checks, before any work, that the file `path` (given as `option`, e.g. --trace) can be
// written as write_file_atomically will: a kind it refuses is refused now; for a file written
// whole its folder is made and proved writable; a device or FIFO must be writable (a FIFO's
// reader is needed only when the output is written). IoError naming both.
inline void prepare_output_file(const std::string& path, const std::string& option) {
    if (path.empty()) return;
    const std::string what = option + " '" + path + "'";
    const OutputTarget target = output_target(path, what);
    if (target.through) {
        errno = 0;
        if (::access(path.c_str(), W_OK) != 0) throw IoError(what + ": cannot be written" + detail::system_reason());
        return;
    }
    detail::make_folder(target.path.parent_path(), what);
    detail::probe_folder(target.path.parent_path(), what);
}

// An option and the path given to it, for the messages of refuse_output_onto_inputs.
struct NamedPath {
    std::string option;
    std::string path;
};

// Refuses (InputError) an output that is the same file as one of `inputs`, before any work: writing it would destroy the input. The files themselves
// are compared (device and inode), so './a.json', 'a.json', a hard link and a symlink all count;
// an empty path or a name that is no file (a preset) never matches.
inline void refuse_output_onto_inputs(const NamedPath& output, const std::vector<NamedPath>& inputs) {
    if (output.path.empty()) return;
    for (const NamedPath& input : inputs) {
        std::error_code error;
        if (input.path.empty() || !std::filesystem::equivalent(output.path, input.path, error) || error) continue;
        throw InputError(output.option + " '" + output.path + "' is the same file as " + input.option + " '" +
                         input.path + "': writing it would destroy it; give " + output.option +
                         " another file");
    }
}

// Checks, before any work, that the folder `dir` (given as `option`) can be made and written.
inline void prepare_output_folder(const std::string& dir, const std::string& option) {
    if (dir.empty()) return;
    const std::string what = option + " '" + dir + "'";
    detail::make_folder(dir, what);
    detail::probe_folder(dir, what);
}

}  // namespace ringjump
