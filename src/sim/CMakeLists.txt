# The simulated world (no DDS): tasks, physics, cameras, encoder, expert and policy.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(MuJoCo REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
armada_add_library(sim
  SOURCES
    source/camera.cpp source/controllers.cpp source/episodes.cpp source/world.cpp
    source/mujoco/physics.cpp source/mujoco/renderer.cpp source/mujoco/world_physics.cpp
  PUBLIC armada::common armada::sim_failure_mix Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE armada::zarr nlohmann_json::nlohmann_json fmt::fmt MuJoCo::MuJoCo OpenGL::EGL OpenGL::OpenGL)
target_include_directories(armada_sim PRIVATE ${OpenCV_INCLUDE_DIRS})

# The failure mix alone, header only, in an include folder of its own
# (failure_mix/include/armada/sim/failure_mix.hpp): what the robot's
# configuration holds of the simulator, without seeing or linking the rest.
add_library(armada_sim_failure_mix INTERFACE)
add_library(armada::sim_failure_mix ALIAS armada_sim_failure_mix)
target_include_directories(armada_sim_failure_mix INTERFACE failure_mix/include)
target_link_libraries(armada_sim_failure_mix INTERFACE armada::common)
