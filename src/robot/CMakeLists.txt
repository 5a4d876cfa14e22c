# The robot node: RobotBackend (the simulation today), the rollout state
# machine without DDS, the episode store, and the node that puts them on DDS.
add_library(armada_robot STATIC
  source/episode_store.cpp
  source/robot_node.cpp
  source/rollout.cpp
  source/sim_backend.cpp)
add_library(armada::robot ALIAS armada_robot)
target_include_directories(armada_robot PUBLIC include PRIVATE source)
target_link_libraries(armada_robot PUBLIC armada::common armada::msgs armada::config armada::fleet
  armada::sim nlohmann_json::nlohmann_json
  PRIVATE armada::policy armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
armada_set_warnings(armada_robot)
