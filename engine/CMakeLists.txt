# motionmill::engine — pure computation (Eigen, oneTBB). No file formats, no HDF5, no CLI.
# Each module folder holds one purpose; its .cpp files are picked up here.
set(engine_modules core math skeleton motion kinematics recover rig retarget constraints solver pipeline
    metrics scheduler)
set(engine_sources "")
foreach(module ${engine_modules})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/${module}/detail/*.cpp)
  list(APPEND engine_sources ${module_sources})
endforeach()
add_library(motionmill_engine STATIC ${engine_sources})
add_library(motionmill::engine ALIAS motionmill_engine)
target_include_directories(motionmill_engine PUBLIC ${MOTIONMILL_SOURCE_ROOT})
target_link_libraries(motionmill_engine PUBLIC Eigen3::Eigen TBB::tbb motionmill_arch
                      PRIVATE motionmill_warnings)
