# Recordings read back: MCAP files decoded into typed armada messages, and the
# episodes they tell (steps after rewinds, indices, alerts, verdicts, operators).
# No participant: analysis and export run offline.
armada_add_library(recording
  SOURCES source/recording.cpp source/episode_trace.cpp
  PUBLIC armada::common armada::msgs armada::messages armada::dds
  PRIVATE armada::mcap fmt::fmt)
