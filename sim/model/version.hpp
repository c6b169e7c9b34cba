// The toolkit's version and the commit it was built from: one place for `ringjump --version`,
// `ringjump.__version__` and the provenance line of every results file.
#pragma once

#include <string>

namespace ringjump {

const char* version();       // CMake's project version, "0.1.0"
const char* build_commit();  // "2faf674", "2faf674-dirty" (uncommitted changes), or "unknown"

// "ringjump 0.1.0, commit 2faf674": what a results file says made it.
inline std::string provenance() {
    return std::string("ringjump ") + version() + ", commit " + build_commit();
}

}  // namespace ringjump
