# armada export: episodes from recordings or episode stores to training data —
# the Diffusion Policy / ARMADA zarr ReplayBuffer (armada::zarr) and robomimic
# HDF5 with Sirius labels (libhdf5).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
armada_add_library(exporter
  SOURCES source/dataset.cpp source/writers.cpp source/expert_library_builder.cpp
  PUBLIC armada::recording armada::zarr
  PRIVATE armada::messages armada::episode_store armada::float_core PkgConfig::HDF5 ${OpenCV_LIBS} nlohmann_json::nlohmann_json
    fmt::fmt)
target_include_directories(armada_exporter PRIVATE ${OpenCV_INCLUDE_DIRS})
