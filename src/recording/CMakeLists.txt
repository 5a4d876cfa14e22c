# Recordings read back: MCAP files decoded into typed armada messages, and the
# episodes they tell (steps after rewinds, indices, alerts, verdicts, operators).
# No participant: analysis and export run offline.
add_library(armada_recording STATIC source/recording.cpp source/episode_trace.cpp)
add_library(armada::recording ALIAS armada_recording)
target_include_directories(armada_recording PUBLIC include PRIVATE source)
target_link_libraries(armada_recording PUBLIC armada::common armada::msgs armada::dds
  PRIVATE armada::mcap fmt::fmt)
armada_set_warnings(armada_recording)
