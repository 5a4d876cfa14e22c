find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
armada_add_library(common
  SOURCES
    source/companion.cpp
    source/config_dir.cpp
    source/durable_file.cpp
    source/estimate.cpp
    source/input_file.cpp
    source/logging.cpp
    source/loop_watch.cpp
    source/process.cpp
    source/shutdown.cpp
    source/systemd.cpp
  PUBLIC spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::SYSTEMD fmt::fmt ${CMAKE_DL_LIBS})
target_compile_definitions(armada_common PRIVATE ARMADA_SOURCE_CONFIG_DIR="${ARMADA_SOURCE_CONFIG_DIR}"
  ARMADA_INSTALL_CONFIG_DIR="${ARMADA_INSTALL_CONFIG_DIR}" ARMADA_MODULE_DIR_FROM_BIN="${ARMADA_MODULE_DIR_FROM_BIN}"
  ARMADA_MODULE_ABI="${ARMADA_MODULE_ABI}")
