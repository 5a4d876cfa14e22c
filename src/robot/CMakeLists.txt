# The robot node: the backends (the simulation, an external arm driver, a
# plugin) and policies (the simulation's, TorchScript, an external policy
# process) the factory picks, the rollout state machine without DDS
# (rollout*.cpp, with its rewind player, teleop follower and episode
# journal), and the node that puts it on DDS.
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
    source/external_backend.cpp
    source/external_policy.cpp
    source/factory.cpp
    source/plugin_backend.cpp
    source/torchscript_policy.cpp
  PUBLIC armada::episode_store armada::common armada::msgs armada::messages armada::config armada::fleet
    armada::float_core armada::sim nlohmann_json::nlohmann_json
  PRIVATE armada::sim_bridge armada::policy armada::dds spdlog::spdlog fmt::fmt Threads::Threads
    ${CMAKE_DL_LIBS})

# What a backend plugin compiles against (armada/robot/backend_plugin.hpp):
# headers only, nothing of armada is linked into a plugin.
find_package(OpenCV REQUIRED COMPONENTS core)
add_library(armada_backend_api INTERFACE)
add_library(armada::backend_api ALIAS armada_backend_api)
target_include_directories(armada_backend_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src/common/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(armada_backend_api PROPERTIES EXPORT_NAME backend_api)
target_link_libraries(armada_backend_api INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core)
target_include_directories(armada_backend_api SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
