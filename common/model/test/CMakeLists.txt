# Test support: random tree URDFs, shared with the Bullet oracle test in sim_bridge/multibody.
add_library(toro_model_test_support STATIC random_urdf.cpp)
target_include_directories(toro_model_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toro_model_test_support PUBLIC toro_model Eigen3::Eigen GTest::gtest)
target_compile_definitions(toro_model_test_support PRIVATE TORO_SOURCE_DIR_FOR_TESTS="${TORO_SOURCE_DIR}")
toro_set_warnings(toro_model_test_support)

toro_add_gtest(model_loader_test SOURCES loader_test.cpp LIBS toro_model_test_support LABELS model)
toro_add_gtest(model_kinematics_test SOURCES kinematics_test.cpp LIBS toro_model_test_support toro_core LABELS model)
toro_add_gtest(model_dynamics_test SOURCES dynamics_test.cpp LIBS toro_model_test_support LABELS model)
toro_add_gtest(model_no_alloc_test SOURCES no_alloc_test.cpp LIBS toro_model_test_support toro_alloc_counter LABELS model)
