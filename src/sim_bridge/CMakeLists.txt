# The simulation's glue to the topics: scenes to and from armada/sim_state,
# shared by the robot's simulation backend and the simulated people.
armada_add_library(sim_bridge
  SOURCES source/sim_state.cpp
  PUBLIC armada::sim armada::msgs)
