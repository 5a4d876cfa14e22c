find_package(OpenSSL REQUIRED)
armada_add_library(dds
  SOURCES
    source/participant.cpp
    source/profiles.cpp
    source/topics.cpp
    source/fastdds_log_bridge.cpp
    source/heartbeat.cpp
    source/example_samples.cpp
    source/locators.cpp
    source/self_check.cpp
    source/security.cpp
    source/sources.cpp
  PUBLIC armada::common armada::msgs fastrtps fastcdr
  PRIVATE spdlog::spdlog OpenSSL::Crypto)
