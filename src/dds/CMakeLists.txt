find_package(OpenSSL REQUIRED)
add_library(armada_dds STATIC
  source/participant.cpp
  source/profiles.cpp
  source/topics.cpp
  source/fastdds_log_bridge.cpp
  source/example_samples.cpp
  source/locators.cpp
  source/self_check.cpp
  source/security.cpp)
add_library(armada::dds ALIAS armada_dds)
target_include_directories(armada_dds PUBLIC include PRIVATE source)
target_link_libraries(armada_dds PUBLIC armada::common armada::msgs fastrtps fastcdr
  PRIVATE spdlog::spdlog OpenSSL::Crypto)
target_compile_definitions(armada_dds PRIVATE ARMADA_SOURCE_CONFIG_DIR="${ARMADA_SOURCE_CONFIG_DIR}")
armada_set_warnings(armada_dds)
