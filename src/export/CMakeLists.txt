# armada export: episodes from recordings or episode stores to training data —
# the Diffusion Policy / ARMADA zarr ReplayBuffer (armada::zarr) and robomimic
# HDF5 with Sirius labels (libhdf5).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(armada_export STATIC source/dataset.cpp source/writers.cpp source/expert_library_builder.cpp)
add_library(armada::export ALIAS armada_export)
target_include_directories(armada_export PUBLIC include PRIVATE source ${OpenCV_INCLUDE_DIRS})
target_link_libraries(armada_export PUBLIC armada::recording armada::zarr
  PRIVATE armada::robot armada::float PkgConfig::HDF5 ${OpenCV_LIBS} nlohmann_json::nlohmann_json fmt::fmt)
armada_set_warnings(armada_export)
