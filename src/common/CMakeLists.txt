find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(armada_common STATIC source/estimate.cpp source/logging.cpp source/process.cpp source/shutdown.cpp
  source/systemd.cpp)
add_library(armada::common ALIAS armada_common)
target_include_directories(armada_common PUBLIC include)
target_link_libraries(armada_common PUBLIC spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads PRIVATE PkgConfig::SYSTEMD)
armada_set_warnings(armada_common)
