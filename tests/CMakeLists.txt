# GoogleTest suites, one executable per top-level folder; test files are *_test.cpp and
# are picked up by glob so adding a test needs no edit here.
include(GoogleTest)

add_library(motionmill_test_common STATIC common/test_util.cpp)
target_link_libraries(motionmill_test_common PUBLIC motionmill::engine GTest::gtest PRIVATE motionmill_warnings)
target_compile_definitions(motionmill_test_common PUBLIC
  MOTIONMILL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIONMILL_SOURCE_DIR="${MOTIONMILL_SOURCE_ROOT}"
  MOTIONMILL_CLI_PATH="$<TARGET_FILE:motionmill>")

function(motionmill_test_suite name dir)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE motionmill_test_common ${ARGN} GTest::gtest_main motionmill_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

motionmill_test_suite(engine_tests engine)
motionmill_test_suite(io_tests io motionmill::io)
motionmill_test_suite(tools_tests tools motionmill::io)
if(TARGET tools_tests)
  add_dependencies(tools_tests motionmill)
endif()
