# motionmill::io — file formats (BVH, positions, HDF5 archive, TOML configs) -> engine types.
set(io_modules common bvh positions hdf5 config library)
set(io_sources "")
foreach(module ${io_modules})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  list(APPEND io_sources ${module_sources})
endforeach()
# The default job is embedded from configs/default.toml (one source of truth).
file(READ ${MOTIONMILL_SOURCE_ROOT}/configs/default.toml MOTIONMILL_DEFAULT_JOB_TOML)
configure_file(config/default_job.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_job.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MOTIONMILL_SOURCE_ROOT}/configs/default.toml)
# The rig presets are embedded too (configs/rigs/*.toml): a file given without a rig is
# matched against them (engine/rig/rig_inference.h), wherever the binary is installed.
file(GLOB rig_presets CONFIGURE_DEPENDS ${MOTIONMILL_SOURCE_ROOT}/configs/rigs/*.toml)
list(SORT rig_presets)
set(MOTIONMILL_BUILTIN_RIGS "")
foreach(preset ${rig_presets})
  get_filename_component(preset_name ${preset} NAME)
  file(READ ${preset} preset_text)
  string(APPEND MOTIONMILL_BUILTIN_RIGS "      {\"${preset_name}\", R\"mmtoml(${preset_text})mmtoml\"},\n")
endforeach()
configure_file(config/builtin_rigs.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_rigs.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${rig_presets})
# libdeflate (Debian libdeflate-dev, tools/setup.sh) deflates the archive's chunks (issue 7).
# PUBLIC: bench_hdf5 compares it with zlib directly. Debian ships no CMake config for it.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY NAMES deflate REQUIRED)
add_library(motionmill_io STATIC ${io_sources} ${CMAKE_CURRENT_BINARY_DIR}/default_job.cpp
            ${CMAKE_CURRENT_BINARY_DIR}/builtin_rigs.cpp)
add_library(motionmill::io ALIAS motionmill_io)
target_include_directories(motionmill_io PUBLIC ${MOTIONMILL_SOURCE_ROOT} ${HDF5_INCLUDE_DIRS} ${LIBDEFLATE_INCLUDE_DIR})
target_link_libraries(motionmill_io PUBLIC motionmill::engine ${HDF5_C_LIBRARIES} ${LIBDEFLATE_LIBRARY} tomlplusplus::tomlplusplus
                      PRIVATE motionmill_warnings)
target_compile_definitions(motionmill_io PUBLIC ${HDF5_DEFINITIONS} PRIVATE MOTIONMILL_VERSION="${PROJECT_VERSION}")
target_link_libraries(motionmill_io PRIVATE OpenSSL::Crypto)
