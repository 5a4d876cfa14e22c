# MCAP files without DDS: the chunked, indexed writer and a reader (docs: issue 9's recorder builds on it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(ZLIB REQUIRED)
add_library(armada_mcap STATIC source/mcap.cpp)
add_library(armada::mcap ALIAS armada_mcap)
target_include_directories(armada_mcap PUBLIC include PRIVATE source)
target_link_libraries(armada_mcap PUBLIC armada::common PRIVATE PkgConfig::ZSTD ZLIB::ZLIB fmt::fmt)
armada_set_warnings(armada_mcap)
