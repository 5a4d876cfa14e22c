# Configuration: the validating YAML reader, the settings every service
# shares, and one schema per service (float, dispatch, robot, operator, record).
armada_add_library(config
  SOURCES
    source/common_settings.cpp
    source/dispatch_config.cpp
    source/float_config.cpp
    source/operator_config.cpp
    source/record_config.cpp
    source/robot_config.cpp
    source/service_config.cpp
    source/yaml_reader.cpp
  PUBLIC armada::common armada::sim_failure_mix yaml-cpp spdlog::spdlog)
