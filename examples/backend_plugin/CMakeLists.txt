# An example robot backend plugin, built against an installed armada
# (cmake --install, docs/connect-your-robot.md):
#
#   cmake -S examples/backend_plugin -B build-plugin -DCMAKE_PREFIX_PATH=/usr && cmake --build build-plugin
#
# and in armada's own tree, for its tests.
cmake_minimum_required(VERSION 3.22)
project(armada_example_backend_plugin LANGUAGES CXX)

if(NOT TARGET armada::backend_api)
  find_package(armada REQUIRED)
endif()
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_library(point_arm_backend MODULE point_arm_backend.cpp)
target_compile_features(point_arm_backend PRIVATE cxx_std_20)
# Only the three plugin functions are seen from outside.
set_target_properties(point_arm_backend PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(point_arm_backend PRIVATE armada::backend_api yaml-cpp ${OpenCV_LIBS})
