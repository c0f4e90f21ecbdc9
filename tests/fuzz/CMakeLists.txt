# libFuzzer targets (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DMOTIONMILL_BUILD_FUZZ=ON.
# The top-level CMakeLists adds this folder when MOTIONMILL_BUILD_FUZZ is ON.
# run_fuzz.sh SECONDS builds and runs bvh_fuzz with a seed corpus made from tests/data/bvh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOTIONMILL_BUILD_FUZZ needs clang (libFuzzer); CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER_ID}")
endif()
set(motionmill_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
# The engine and io libraries are instrumented too (coverage + sanitizers inside the parser).
target_compile_options(motionmill_engine PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g)
target_compile_options(motionmill_io PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g)
# Whatever links the instrumented libraries needs the sanitizer runtimes.
target_link_options(motionmill_engine INTERFACE -fsanitize=address,undefined)

add_executable(bvh_fuzz bvh_fuzz.cpp)
target_compile_options(bvh_fuzz PRIVATE ${motionmill_fuzz_flags})
target_link_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(bvh_fuzz PRIVATE motionmill::io motionmill_warnings)
