# GoogleTest suites: one executable per module folder (tests/engine/kinematics ->
# engine_kinematics_tests), picked up by glob so adding a test needs no edit here.
include(GoogleTest)

# The test code itself compiles at -O1 in Release: the engine and io libraries it checks
# keep -O3; a solver test file builds in 11 s instead of 19 s (CI's 20-minute budget).
# Results are the same bits: no FMA contraction (motionmill_arch), no fast-math.
add_library(motionmill_test_options INTERFACE)
target_compile_options(motionmill_test_options INTERFACE $<$<CONFIG:Release>:-O1>)

add_library(motionmill_test_common STATIC common/test_util.cpp)
target_link_libraries(motionmill_test_common PUBLIC motionmill::io GTest::gtest motionmill_test_options
                      PRIVATE motionmill_warnings)
target_compile_definitions(motionmill_test_common PUBLIC
  MOTIONMILL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIONMILL_SOURCE_DIR="${MOTIONMILL_SOURCE_ROOT}"
  MOTIONMILL_CLI_PATH="$<TARGET_FILE:motionmill>")

foreach(area engine io tools)
  file(GLOB module_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*)
  foreach(dir ${module_dirs})
    if(NOT IS_DIRECTORY ${dir})
      continue()
    endif()
    get_filename_component(module ${dir} NAME)
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
    if(NOT sources)
      continue()
    endif()
    set(name ${area}_${module}_tests)
    add_executable(${name} ${sources})
    # Four test files per compiler run: gtest and Eigen are parsed once for them.
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
    target_link_libraries(${name} PRIVATE motionmill_test_common GTest::gtest_main motionmill_warnings)
    add_dependencies(${name} motionmill)  # CLI end-to-end tests run the executable
    # tests/tools/scale/ (200k-frame clip, kill -9 + resume) is labelled slow: CI runs it
    # in Release only (ctest -LE slow under the sanitizers).
    set(labels unit)
    if(module STREQUAL "scale")
      set(labels slow)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${labels})
  endforeach()
endforeach()
