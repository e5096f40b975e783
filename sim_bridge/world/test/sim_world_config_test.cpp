#include <gtest/gtest.h>

#include "toro/sim/world_config.hpp"

TEST(SimWorldConfig, ShippedFilesLoad) {
  EXPECT_NO_THROW(toro::sim::loadPhysicsConfig(toro::sim::defaultPhysicsConfigPath()));
}
