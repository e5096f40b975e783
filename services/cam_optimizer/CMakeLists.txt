# cam_optimizer: whole-body motion optimizer of the CAM eq. (8)-(10), eq. (19): library toro_cam_optimizer
# (no DDS) + the thin node + tests.

set(_cam_config_dir ${CMAKE_CURRENT_SOURCE_DIR}/config)

add_library(toro_cam_optimizer STATIC src/config.cpp src/task_map.cpp src/optimizer.cpp src/record.cpp)
target_include_directories(toro_cam_optimizer PUBLIC include)
target_link_libraries(toro_cam_optimizer PUBLIC toro_core toro_model toro_qp Eigen3::Eigen)
target_compile_features(toro_cam_optimizer PUBLIC cxx_std_20)
toro_set_warnings(toro_cam_optimizer)

toro_add_service_node(cam_optimizer LIBRARY toro_cam_optimizer
                      DEFINITIONS TORO_URDF_PATH="${TORO_URDF_PATH}" TORO_CAM_CONFIG_DIR="${_cam_config_dir}")

if(TORO_BUILD_TESTS)
  # One executable; it interposes malloc & co. to count the allocations made inside step().
  toro_add_gtest(cam_optimizer_test SOURCES test/optimizer_test.cpp test/convert_test.cpp
                 LIBS toro_cam_optimizer_convert toro_posture toro_alloc_counter toro_test_support
                      toro_robot_postures
                 TIMEOUT 120 LABELS cam_optimizer)
  target_compile_definitions(cam_optimizer_test PRIVATE TORO_URDF_PATH="${TORO_URDF_PATH}"
                             TORO_CAM_CONFIG_DIR="${_cam_config_dir}"
                             TORO_POSTURE_SCENARIO_DIR="${TORO_SOURCE_DIR}/common/posture/scenarios")
endif()
