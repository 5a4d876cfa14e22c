# The learned visuomotor policy (LibTorch): the network as TorchScript, its
# behaviour-cloning training from the zarr ReplayBuffer, and its use in the
# simulation. The only library that includes LibTorch's headers.
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
armada_add_library(policy
  SOURCES
    source/visuomotor_policy.cpp
    source/training.cpp
    source/sim_policy.cpp
    source/policy_cache.cpp
  PUBLIC armada::common armada::zarr armada::sim nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE ${TORCH_LIBRARIES} fmt::fmt spdlog::spdlog)
target_include_directories(armada_policy PRIVATE ${OpenCV_INCLUDE_DIRS})
target_include_directories(armada_policy SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
