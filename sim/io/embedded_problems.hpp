// The problems/ folder, embedded at build time (CMakeLists.txt), so that presets, the paper's
// tables and the example rings work from any folder.
#pragma once

#include <string>

namespace ringjump {

// The text of problems/NAME.json as built; nullptr if there is none.
const char* embedded_problem_text(const std::string& name);

}  // namespace ringjump
