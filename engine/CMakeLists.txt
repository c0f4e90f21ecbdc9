# motionmill::engine — pure computation (Eigen, oneTBB). No file formats, no HDF5, no CLI.
# Sources are listed per module; each module folder holds one purpose (see README there).
add_library(motionmill_engine STATIC
  core/status.cpp
  math/so3.cpp
  math/euler.cpp
  skeleton/skeleton.cpp
  skeleton/measure.cpp
  motion/motion.cpp
  kinematics/fk.cpp
)
add_library(motionmill::engine ALIAS motionmill_engine)
target_include_directories(motionmill_engine PUBLIC ${MOTIONMILL_SOURCE_ROOT})
target_link_libraries(motionmill_engine PUBLIC Eigen3::Eigen TBB::tbb motionmill_arch
                      PRIVATE motionmill_warnings)
