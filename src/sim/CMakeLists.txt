# The simulated world (no DDS): tasks, physics, cameras, encoder, expert and policy.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
add_library(armada_sim STATIC
  source/camera.cpp
  source/controllers.cpp
  source/episodes.cpp
  source/world.cpp)
add_library(armada::sim ALIAS armada_sim)
target_include_directories(armada_sim PUBLIC include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armada_sim PUBLIC armada::common Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE armada::zarr nlohmann_json::nlohmann_json fmt::fmt)
armada_set_warnings(armada_sim)
