add_subdirectory(common)
add_subdirectory(config)
add_subdirectory(dds)
add_subdirectory(cli)
