# motionmill::io — file formats (BVH, positions, HDF5 archive, TOML configs) -> engine types.
add_library(motionmill_io STATIC
  common/text_file.cpp
)
add_library(motionmill::io ALIAS motionmill_io)
target_include_directories(motionmill_io PUBLIC ${MOTIONMILL_SOURCE_ROOT} ${HDF5_INCLUDE_DIRS})
target_link_libraries(motionmill_io PUBLIC motionmill::engine ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus
                      PRIVATE motionmill_warnings)
target_compile_definitions(motionmill_io PUBLIC ${HDF5_DEFINITIONS})
