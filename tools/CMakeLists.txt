# The motionmill CLI: main.cpp is thin; each subcommand lives in its own cmd_*.cpp.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/motionmill/*.cpp)
add_executable(motionmill ${cli_sources})
target_link_libraries(motionmill PRIVATE motionmill::io CLI11::CLI11 motionmill_warnings)
target_compile_definitions(motionmill PRIVATE
  MOTIONMILL_VERSION="${PROJECT_VERSION}"
  MOTIONMILL_DATA_DIR="${MOTIONMILL_DATA_DIR}")
if(MOTIONMILL_TBBMALLOC)
  target_link_libraries(motionmill PRIVATE TBB::tbbmalloc_proxy)
endif()
