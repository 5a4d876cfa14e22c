# The robot's append-only episode store (docs/robot.md): written by the robot
# node, read by export, post-training and the tests. No DDS.
armada_add_library(episode_store
  SOURCES source/episode_store.cpp
  PUBLIC armada::common nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
