# zarr v2 directory stores (own writer and reader, Blosc from Debian's
# libblosc) and the Diffusion Policy ReplayBuffer layout read back for training.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
armada_add_library(zarr
  SOURCES source/zarr_array.cpp source/replay_buffer.cpp
  PUBLIC armada::common nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::BLOSC fmt::fmt)
