find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
armada_add_library(common
  SOURCES
    source/estimate.cpp
    source/logging.cpp
    source/process.cpp
    source/shutdown.cpp
    source/systemd.cpp
  PUBLIC spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::SYSTEMD)
