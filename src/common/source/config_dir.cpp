#include "armada/common/config_dir.hpp"

#include <cstdlib>
#include <system_error>

#include "executable_dir.hpp"

namespace armada {

namespace fs = std::filesystem;

namespace {

fs::path installed_config_dir() {
    std::error_code error;
    const fs::path bin = executable_dir(error);
    return error ? fs::path{} : bin / ".." / "share" / "armada" / "config";
}

}  // namespace

fs::path config_dir() {
    if (const char* dir = std::getenv("ARMADA_CONFIG_DIR"); dir && *dir) {
        return fs::path(dir);
    }
    std::error_code error;
    const fs::path installed = installed_config_dir();
    if (!installed.empty() && fs::is_regular_file(installed / "qos.xml", error)) {
        return fs::weakly_canonical(installed, error);
    }
    // A program built against an installed armada runs from anywhere: the install's own folder.
    if (fs::is_regular_file(fs::path(ARMADA_INSTALL_CONFIG_DIR) / "qos.xml", error)) {
        return fs::path(ARMADA_INSTALL_CONFIG_DIR);
    }
    return fs::path(ARMADA_SOURCE_CONFIG_DIR);
}

fs::path config_file(const fs::path& relative) {
    const fs::path first = config_dir() / relative;
    std::error_code error;
    for (const fs::path& dir : {config_dir(), installed_config_dir(), fs::path(ARMADA_INSTALL_CONFIG_DIR),
                                fs::path(ARMADA_SOURCE_CONFIG_DIR)}) {
        if (!dir.empty() && fs::is_regular_file(dir / relative, error)) {
            return dir / relative;
        }
    }
    return first;
}

}  // namespace armada
