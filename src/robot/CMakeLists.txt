# The robot node: RobotBackend (the simulation today), the rollout state
# machine without DDS (rollout*.cpp, with its rewind player, teleop follower
# and episode journal), the episode store, and the node that puts it on DDS.
armada_add_library(robot
  SOURCES
    source/robot_node.cpp
    source/episode_journal.cpp
    source/rewind_player.cpp
    source/rollout.cpp
    source/rollout_messages.cpp
    source/rollout_operator.cpp
    source/rollout_samples.cpp
    source/teleop_follower.cpp
    source/sim_backend.cpp
  PUBLIC armada::episode_store armada::common armada::msgs armada::config armada::fleet armada::float_core armada::sim
    nlohmann_json::nlohmann_json
  PRIVATE armada::messages armada::sim_bridge armada::policy armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
