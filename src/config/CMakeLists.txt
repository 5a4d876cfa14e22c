armada_add_library(config
  SOURCES source/yaml_reader.cpp source/service_config.cpp
  PUBLIC armada::common yaml-cpp spdlog::spdlog)
