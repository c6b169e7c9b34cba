// Error types: bad input (exit 2 at the command line), a run that went unstable (exit 3) and an
// output that cannot be written (exit 4), each with a message that says what and where.
#pragma once

#include <stdexcept>
#include <string>

namespace ringjump {

// A problem, shape or constant that cannot be used, with a message that says what and where.
class InputError : public std::runtime_error {
public:
    explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// A run (or every run of a study or fit) went unstable: the input was usable, the numerics not.
class UnstableError : public std::runtime_error {
public:
    explicit UnstableError(const std::string& what) : std::runtime_error(what) {}
};

// An output file or folder that cannot be made or written, naming the path.
class IoError : public std::runtime_error {
public:
    explicit IoError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace ringjump
