// Error types: bad input (exit 2 at the command line) apart from a run that went unstable (exit 3).
#pragma once

#include <stdexcept>
#include <string>

namespace ringjump {

// A problem, shape or constant that cannot be used, with a message that says what and where.
class InputError : public std::runtime_error {
public:
    explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace ringjump
