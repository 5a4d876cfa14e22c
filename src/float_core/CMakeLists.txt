# FLOAT: pure algorithm (Eigen, no DDS), shared by the service, the robot, benchmarks and offline tools.
armada_add_library(float_core
  SOURCES
    source/alert_tracker.cpp
    source/calibration.cpp
    source/detector.cpp
    source/detector_run.cpp
    source/expert_library.cpp
    source/kernels.cpp
    source/npy.cpp
    source/online_float.cpp
    source/rewind.cpp
    source/vector_math.cpp
  PUBLIC armada::common Eigen3::Eigen
  PRIVATE armada::config yaml-cpp fmt::fmt)
# Vectorised reductions in the Sinkhorn kernels without -ffast-math.
target_compile_options(armada_float_core PRIVATE -fopenmp-simd)
set_source_files_properties(source/vector_math.cpp PROPERTIES COMPILE_OPTIONS "-ffast-math")
