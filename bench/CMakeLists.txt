# Google Benchmark executables; build Release (the release preset) before trusting figures.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE motionmill::io benchmark::benchmark motionmill_warnings)
  target_include_directories(${name} PRIVATE ${MOTIONMILL_SOURCE_ROOT})
  target_compile_definitions(${name} PRIVATE MOTIONMILL_SOURCE_DIR="${MOTIONMILL_SOURCE_ROOT}")
endforeach()
# The parse benches run with the CLI's allocator (the e2e parse-only limit included).
if(MOTIONMILL_TBBMALLOC)
  target_link_libraries(bench_e2e_parse_only PRIVATE TBB::tbbmalloc_proxy)
  target_link_libraries(bench_bvh_parse PRIVATE TBB::tbbmalloc_proxy)
endif()
