cmake_minimum_required(VERSION 3.25)
project(motionmill VERSION 0.1.0 LANGUAGES C CXX)

# Options, printed below so a build log says what was selected.
option(MOTIONMILL_NATIVE "Compile for the build machine's SIMD (-march=native)" ON)
option(MOTIONMILL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MOTIONMILL_BUILD_BENCH "Build the Google Benchmark executables" ON)
option(MOTIONMILL_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(MOTIONMILL_WERROR "Treat warnings as errors" OFF)
# The CLI replaces malloc with oneTBB's scalable allocator (tbbmalloc_proxy): it caches
# freed per-clip arrays per thread instead of returning them to the kernel, which removed
# a third of a library run's time (page faults) and cut its peak RSS 7x (issue 7).
# Sanitizer builds keep their own allocator.
option(MOTIONMILL_TBBMALLOC "Link the CLI with oneTBB's malloc replacement" ON)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize" OR MOTIONMILL_BUILD_FUZZ)
  set(MOTIONMILL_TBBMALLOC OFF CACHE BOOL "" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of source files (SHA-NI when the CPU has it)
if(MOTIONMILL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(MOTIONMILL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# One place for warnings; every target links it PRIVATE.
add_library(motionmill_warnings INTERFACE)
target_compile_options(motionmill_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${MOTIONMILL_WERROR}>:-Werror>
                       # GCC 12 reports false -Wrestrict on `"lit" + std::string` at -O3 (GCC PR 105329).
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                       # GCC 12 + AVX-512 warns falsely inside its own intrinsics headers when
                       # Eigen reduces dynamic vectors (GCC PR 105593).
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

add_library(motionmill_arch INTERFACE)
# No FMA contraction: a frame must give the same bits whichever SIMD lane or scalar tail
# computes it, so results never depend on shard boundaries or thread count.
target_compile_options(motionmill_arch INTERFACE -ffp-contract=off
                       # libm's errno is never read here; without it a loop's std::sqrt
                       # vectorises (the IEEE sqrt in every lane: the same bits as scalar).
                       -fno-math-errno)
if(MOTIONMILL_NATIVE)
  target_compile_options(motionmill_arch INTERFACE -march=native)
endif()

# Source root on the include path: #include "engine/math/so3.h".
set(MOTIONMILL_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(MOTIONMILL_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(engine)
add_subdirectory(io)
add_subdirectory(tools)
if(MOTIONMILL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOTIONMILL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MOTIONMILL_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

message(STATUS "motionmill ${PROJECT_VERSION}: build=${CMAKE_BUILD_TYPE} native=${MOTIONMILL_NATIVE} "
               "tests=${MOTIONMILL_BUILD_TESTS} bench=${MOTIONMILL_BUILD_BENCH} fuzz=${MOTIONMILL_BUILD_FUZZ} "
               "werror=${MOTIONMILL_WERROR} tbbmalloc=${MOTIONMILL_TBBMALLOC}")
