// The constants a command runs on (commands.hpp, ConstantsChoice).

#include <sstream>

#include "commands.hpp"

namespace ringjump::commands {

std::string ConstantsChoice::describe() const {
    std::ostringstream out;
    out << (file.empty() ? std::string("the paper's constants") : "the constants of " + file);
    if (!problem_ring.empty()) out << ", the problem's ring " << ring_json(problem_ring).dump();
    if (!ring.empty()) out << ", the ring " << ring_json(ring).dump();
    for (const auto& [name, value] : flags) out << ", " << name << " = " << value;
    return out.str();
}

}  // namespace ringjump::commands
