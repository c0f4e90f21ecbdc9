# The motionmill CLI: main.cpp is thin; each subcommand lives in its own file.
add_executable(motionmill
  motionmill/main.cpp
  motionmill/cmd_demo.cpp
)
target_link_libraries(motionmill PRIVATE motionmill::io CLI11::CLI11 motionmill_warnings)
target_compile_definitions(motionmill PRIVATE
  MOTIONMILL_VERSION="${PROJECT_VERSION}"
  MOTIONMILL_DATA_DIR="${MOTIONMILL_DATA_DIR}")
