#pragma once

// Internal: the folder of the running executable, from which the installed
// configuration and the modules are found (config_dir.cpp, companion.cpp).

#include <filesystem>
#include <system_error>

namespace armada {

inline std::filesystem::path executable_dir(std::error_code& error) {
    return std::filesystem::read_symlink("/proc/self/exe", error).parent_path();
}

}  // namespace armada
