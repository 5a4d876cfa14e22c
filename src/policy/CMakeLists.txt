# The learned visuomotor policy: the network as TorchScript, its
# behaviour-cloning training from the zarr ReplayBuffer, and its use in the
# simulation. armada_policy links no LibTorch: what needs it is the
# armada-torch module (source/torch/), which the library loads on first use
# (source/torch_engine.hpp), so that the executable runs where LibTorch is
# not installed. The module is the only code that includes LibTorch's headers.
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
armada_add_library(policy
  SOURCES
    source/torch_engine.cpp
    source/visuomotor_policy.cpp
    source/training.cpp
    source/sim_policy.cpp
    source/policy_cache.cpp
  PUBLIC armada::common armada::zarr armada::sim nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE fmt::fmt spdlog::spdlog)
target_include_directories(armada_policy PRIVATE ${OpenCV_INCLUDE_DIRS})

armada_add_module(torch
  SOURCES source/torch/torch_module.cpp source/torch/torch_policy.cpp source/torch/torch_training.cpp
  LIBS armada::policy ${TORCH_LIBRARIES} ${OpenCV_LIBS} fmt::fmt
  COMPONENT torch)
target_include_directories(armada_torch_module PRIVATE source ${OpenCV_INCLUDE_DIRS})
target_include_directories(armada_torch_module SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
