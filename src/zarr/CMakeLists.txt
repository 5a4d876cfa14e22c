# zarr v2 directory stores (own writer and reader, Blosc from Debian's
# libblosc) and the Diffusion Policy ReplayBuffer layout read back for training.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
add_library(armada_zarr STATIC source/zarr_array.cpp source/replay_buffer.cpp)
add_library(armada::zarr ALIAS armada_zarr)
target_include_directories(armada_zarr PUBLIC include)
target_link_libraries(armada_zarr PUBLIC armada::common nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::BLOSC fmt::fmt)
armada_set_warnings(armada_zarr)
