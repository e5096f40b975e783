// The harness's run-folder rule, seen from outside (test/integration/CMakeLists.txt runs this program
// twice and looks at the temp dir): a folder from freshDir is gone after a passing program and kept, and
// named on stderr, after a failing one (HARNESS_SELFTEST_FAIL=1 makes the test fail).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "harness.hpp"

TEST(HarnessRunFolders, AFolderWithARecordingOutlivesOnlyAFailure) {
  const std::string dir = toro::test::freshDir("selftest");
  std::ofstream(dir + "/recording.csv") << "tick\n0\n";
  if (const char* fail = std::getenv("HARNESS_SELFTEST_FAIL"); fail != nullptr && std::string(fail) == "1")
    ADD_FAILURE() << "failing on purpose (HARNESS_SELFTEST_FAIL=1)";
}
