# toro_sim_multibody: btMultiBody built from a toro::model::Model, state conversion, and the Bullet
# forward-dynamics oracle used to prove toro_model.
if(NOT TARGET PkgConfig::BULLET)
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
endif()

add_library(toro_sim_multibody STATIC src/multibody_builder.cpp)
target_include_directories(toro_sim_multibody PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_sim_multibody PUBLIC toro_model PkgConfig::BULLET Eigen3::Eigen)
toro_set_warnings(toro_sim_multibody)

if(TORO_BUILD_TESTS AND TARGET toro_model_test_support)
  toro_add_gtest(model_bullet_oracle SOURCES test/bullet_oracle_test.cpp LIBS toro_sim_multibody toro_model_test_support
                 LABELS model)
endif()
