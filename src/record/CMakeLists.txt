# armada record: every topic to MCAP (armada::mcap), the IDL text as each channel's schema.
file(GLOB ARMADA_IDL_FILES ${CMAKE_SOURCE_DIR}/idl/*.idl)
set(idl_text ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_custom_command(
  OUTPUT ${idl_text}
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${CMAKE_SOURCE_DIR}/idl -DOUT=${idl_text} -P ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${ARMADA_IDL_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding idl/*.idl for MCAP schemas"
  VERBATIM)
add_library(armada_record STATIC source/recorder.cpp ${idl_text})
add_library(armada::record ALIAS armada_record)
target_include_directories(armada_record PUBLIC include PRIVATE source)
target_link_libraries(armada_record PUBLIC armada::common armada::config
  PRIVATE armada::dds armada::mcap spdlog::spdlog fmt::fmt Threads::Threads)
armada_set_warnings(armada_record)
