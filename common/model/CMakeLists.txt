# toro_model: robot model from URDF (urdfdom + tinyxml2) and rigid-body dynamics on Eigen.
if(NOT TARGET urdfdom::urdfdom_model)
  find_package(urdfdom REQUIRED)
endif()
if(NOT TARGET tinyxml2::tinyxml2)
  find_package(tinyxml2 REQUIRED)
endif()

add_library(toro_model
  src/loader.cpp
  src/configuration.cpp
  src/kinematics.cpp
  src/dynamics.cpp
  src/centroidal.cpp
  src/robot_model.cpp)
target_include_directories(toro_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_model PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2)
# robot_model.cpp checks the URDF against the bus layout (header-only part of toro_core).
target_include_directories(toro_model PRIVATE ${TORO_SOURCE_DIR}/common/core/include)
set_target_properties(toro_model PROPERTIES POSITION_INDEPENDENT_CODE ON)
toro_set_warnings(toro_model)

if(TORO_BUILD_TESTS)
  add_subdirectory(test)
endif()
if(TORO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
