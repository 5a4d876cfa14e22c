# MCAP files without DDS: the chunked, indexed writer and a reader (docs: issue 9's recorder builds on it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(ZLIB REQUIRED)
armada_add_library(mcap
  SOURCES source/reader.cpp source/writer.cpp
  PUBLIC armada::common
  PRIVATE PkgConfig::ZSTD ZLIB::ZLIB fmt::fmt)
