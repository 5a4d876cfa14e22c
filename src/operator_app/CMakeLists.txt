# The operator's side without a window: the fleet model and the console's
# drawing (tested headless), the simulated operator, the supervisor and the
# reviewer, the teleoperation command. The window itself is src/console.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

armada_add_library(operator_app
  SOURCES
    source/console_render.cpp
    source/fleet_model.cpp
    source/judgement.cpp
    source/recovery.cpp
    source/reviewer.cpp
    source/simulated_operator.cpp
    source/supervisor.cpp
    source/teleop_command.cpp
  PUBLIC armada::common armada::config armada::msgs armada::sim ${OpenCV_LIBS}
  PRIVATE armada::messages armada::sim_bridge armada::fleet armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
