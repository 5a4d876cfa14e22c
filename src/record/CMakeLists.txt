# armada record: every topic to MCAP (armada::mcap), the IDL text as each channel's schema.
file(GLOB ARMADA_IDL_FILES ${CMAKE_SOURCE_DIR}/idl/*.idl)
set(idl_text ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_custom_command(
  OUTPUT ${idl_text}
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${CMAKE_SOURCE_DIR}/idl -DOUT=${idl_text} -P ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${ARMADA_IDL_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding idl/*.idl for MCAP schemas"
  VERBATIM)
armada_add_library(record
  SOURCES source/recorder.cpp ${idl_text}
  PUBLIC armada::common armada::config
  PRIVATE armada::dds armada::mcap spdlog::spdlog fmt::fmt Threads::Threads)
