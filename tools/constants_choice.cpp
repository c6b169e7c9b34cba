// The constants a command runs on (commands.hpp, ConstantsChoice).

#include <sstream>

#include <ringjump/errors.hpp>

#include "commands.hpp"

namespace ringjump::commands {

ConstantsFile ConstantsChoice::read() const {
    if (file.empty()) return {};
    return read_constants_file(file);
}

PhysicalConstants ConstantsChoice::resolve() const {
    PhysicalConstants c = file.empty() ? PhysicalConstants{} : apply_constants(read());
    for (const auto& [name, value] : flags) set_constant(c, name, value);
    if (const std::string problem = c.validate(); !problem.empty())
        throw InputError("non-physical constant: " + problem);
    return c;
}

std::map<std::string, double> ConstantsChoice::shape_widths() const {
    return file.empty() ? std::map<std::string, double>{} : read().shape_widths;
}

std::string ConstantsChoice::describe() const {
    std::ostringstream out;
    out << (file.empty() ? std::string("the paper's constants") : "the constants of " + file);
    for (const auto& [name, value] : flags) out << ", " << name << " = " << value;
    return out.str();
}

}  // namespace ringjump::commands
