# libFuzzer targets (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DMOTIONMILL_BUILD_FUZZ=ON.
# The top-level CMakeLists adds this folder when MOTIONMILL_BUILD_FUZZ is ON.
# run_fuzz.sh SECONDS builds and runs bvh_fuzz with a seed corpus made from tests/data/bvh,
# then deflate_fuzz (level 1's encoder against zlib inflate).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOTIONMILL_BUILD_FUZZ needs clang (libFuzzer); CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER_ID}")
endif()
set(motionmill_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
# Only what the BVH and positions readers use is compiled, instrumented (coverage +
# sanitizers inside the parsers): the engine modules below and io/bvh, io/positions,
# io/common. With the whole engine and io libraries the CI fuzz build took 154 s instead of ~33 s.
set(fuzz_sources "")
foreach(dir engine/core engine/math engine/skeleton engine/motion engine/kinematics engine/recover io/bvh
        io/positions io/common)
  file(GLOB dir_sources CONFIGURE_DEPENDS ${MOTIONMILL_SOURCE_ROOT}/${dir}/*.cpp
       ${MOTIONMILL_SOURCE_ROOT}/${dir}/detail/*.cpp)
  list(APPEND fuzz_sources ${dir_sources})
endforeach()
add_library(motionmill_bvh_fuzzlib STATIC ${fuzz_sources})
target_include_directories(motionmill_bvh_fuzzlib PUBLIC ${MOTIONMILL_SOURCE_ROOT})
# OpenSSL: io/common/sha256.cpp (the BVH reader's hash where the build has no SHA extensions,
# as this one, built without -march=native).
target_link_libraries(motionmill_bvh_fuzzlib PUBLIC Eigen3::Eigen TBB::tbb OpenSSL::Crypto motionmill_arch
                      PRIVATE motionmill_warnings)
target_compile_options(motionmill_bvh_fuzzlib PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g)

add_executable(bvh_fuzz bvh_fuzz.cpp)
target_compile_options(bvh_fuzz PRIVATE ${motionmill_fuzz_flags})
target_link_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(bvh_fuzz PRIVATE motionmill_bvh_fuzzlib motionmill_warnings)

# Positions files read as a run reads them (columns, parents-first topology, recovery).
add_executable(positions_fuzz positions_fuzz.cpp)
target_compile_options(positions_fuzz PRIVATE ${motionmill_fuzz_flags})
target_link_options(positions_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(positions_fuzz PRIVATE motionmill_bvh_fuzzlib motionmill_warnings)

# Level 1's deflate encoder alone (io/hdf5/fast_deflate.cpp), checked against zlib inflate;
# libdeflate gives it Adler-32 (LIBDEFLATE_* as io/CMakeLists.txt found them).
find_package(ZLIB REQUIRED)
add_executable(deflate_fuzz deflate_fuzz.cpp ${MOTIONMILL_SOURCE_ROOT}/io/hdf5/fast_deflate.cpp)
target_include_directories(deflate_fuzz PRIVATE ${MOTIONMILL_SOURCE_ROOT} ${LIBDEFLATE_INCLUDE_DIR})
target_compile_options(deflate_fuzz PRIVATE ${motionmill_fuzz_flags})
target_link_options(deflate_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(deflate_fuzz PRIVATE ${LIBDEFLATE_LIBRARY} ZLIB::ZLIB motionmill_arch motionmill_warnings)
