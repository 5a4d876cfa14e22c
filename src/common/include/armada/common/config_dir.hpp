#pragma once

#include <filesystem>

namespace armada {

// The folder holding loopback.xml, qos.xml, the service YAML files and the
// simulator's scenes: $ARMADA_CONFIG_DIR, else the installed
// share/armada/config next to the executable, else the source tree's
// config/ (a build-tree run).
std::filesystem::path config_dir();

// A file the product ships under config/ (the simulator's scenes): looked for
// in config_dir(), then the installed share folder, then the source tree, so
// a site folder ($ARMADA_CONFIG_DIR=/etc/armada) need not copy it; where none
// has it, the path in config_dir(), for the error to name.
std::filesystem::path config_file(const std::filesystem::path& relative);

}  // namespace armada
