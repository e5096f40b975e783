# common/robot: the project's robot description (toro.urdf) and the tests that pin its facts.
# TORO_URDF_PATH (the top-level CMakeLists.txt) names this folder's toro.urdf.

if(TORO_BUILD_TESTS)
  find_program(TORO_CHECK_URDF check_urdf)
  if(TORO_CHECK_URDF)
    add_test(NAME robot_urdf_check COMMAND ${TORO_CHECK_URDF} ${TORO_URDF_PATH})
    set_tests_properties(robot_urdf_check PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION "Successfully Parsed XML")
  else()
    message(WARNING "check_urdf (liburdfdom-tools) not found: robot_urdf_check is not registered")
  endif()

  find_package(urdfdom REQUIRED)
  toro_add_gtest(robot_urdf_facts_test SOURCES test/robot_urdf_facts_test.cpp
                 LIBS urdfdom::urdfdom_model Eigen3::Eigen toro_core toro_test_support TIMEOUT 60 LABELS robot)
  target_compile_definitions(robot_urdf_facts_test PRIVATE TORO_URDF_PATH="${TORO_URDF_PATH}")
endif()
