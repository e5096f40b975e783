# Test-only fake service: honours the services' common flags and misbehaves on request.
add_executable(launch_fake_service fake_service.cpp)
toro_set_warnings(launch_fake_service)

# Like toro_add_gtest, plus the launch_ prefix on every ctest name (ctest -R launch_).
function(launch_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main toro_test_support)
  toro_set_warnings(${name})
  gtest_discover_tests(${name} TEST_PREFIX launch_ DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60 LABELS launch)
endfunction()

launch_add_gtest(launch_profile_test profile_test.cpp)
target_link_libraries(launch_profile_test PRIVATE toro_launch_lib)
target_compile_definitions(launch_profile_test PRIVATE
  TORO_LAUNCH_TEST_PROFILES="${CMAKE_CURRENT_SOURCE_DIR}/profiles"
  TORO_DEPLOY_PROFILES="${CMAKE_CURRENT_SOURCE_DIR}/../../profiles")

launch_add_gtest(launch_launcher_test launcher_test.cpp)
target_link_libraries(launch_launcher_test PRIVATE Threads::Threads)
add_dependencies(launch_launcher_test toro_launch launch_fake_service)
target_compile_definitions(launch_launcher_test PRIVATE
  TORO_LAUNCH_EXE="$<TARGET_FILE:toro_launch>"
  TORO_FAKE_SERVICE_EXE="$<TARGET_FILE:launch_fake_service>"
  TORO_LAUNCH_TEST_PROFILES="${CMAKE_CURRENT_SOURCE_DIR}/profiles"
  TORO_DEPLOY_PROFILES="${CMAKE_CURRENT_SOURCE_DIR}/../../profiles")
