// Loader: every rejected input gets a ModelError naming the input, the element and (where tied to an
// element) the line.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "test_util.hpp"

namespace toro::model::testing {
namespace {

// An <inertial> element (on one line) with these values as written; ixz = iyz = 0.
struct InertialValues {
  std::string mass = "1", ixx = "0.1", ixy = "0", iyy = "0.1", izz = "0.1";
};
std::string inertial(const InertialValues& v = {}) {
  return "<inertial><mass value=\"" + v.mass + "\"/><inertia ixx=\"" + v.ixx + "\" ixy=\"" + v.ixy +
         "\" ixz=\"0\" iyy=\"" + v.iyy + "\" iyz=\"0\" izz=\"" + v.izz + "\"/></inertial>";
}

std::string link(const std::string& name, const std::string& inertial_element = inertial()) {
  return "<link name=\"" + name + "\">" + inertial_element + "</link>\n";
}
std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, const std::string& extra = "") {
  const bool limited = type == "revolute" || type == "prismatic";
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><axis xyz=\"0 0 1\"/>" +
         (limited ? "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"2\"/>" : "") + extra +
         "</joint>\n";
}
std::string robot(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n" + body + "</robot>\n";
}

// Expects a ModelError whose message contains every fragment.
void expectError(const std::string& xml, const std::vector<std::string>& fragments) {
  try {
    loadModelFromUrdfString(xml, BaseType::kFloating, "bad.urdf");
    ADD_FAILURE() << "no error for:\n" << xml;
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.urdf"), std::string::npos) << msg;
    for (const auto& f : fragments)
      EXPECT_NE(msg.find(f), std::string::npos) << "missing '" << f << "' in: " << msg;
  }
}

TEST(Loader, ValidMinimalModel) {
  const Model m = loadModelFromUrdfString(
      robot(link("a") + link("b") + link("c", "") + joint("j1", "revolute", "a", "b") +
            joint("tool", "fixed", "b", "c", "<origin xyz=\"0 0 0.5\"/>")));
  EXPECT_EQ(m.njoints, 1);
  EXPECT_EQ(m.nq, 8);
  EXPECT_EQ(m.nv, 7);
  EXPECT_EQ(m.frames.size(), 3u);
  EXPECT_EQ(m.frames[m.frameId("c")].body, 1);
  EXPECT_NEAR(m.frames[m.frameId("c")].placement.translation().z(), 0.5, 1e-15);
  EXPECT_DOUBLE_EQ(m.total_mass, 2.0);
  EXPECT_EQ(m.findFrame("nope"), -1);
  EXPECT_THROW(m.frameId("nope"), ModelError);
  const Model fixed = loadModelFromUrdfString(
      robot(link("a") + link("b") + joint("j1", "continuous", "a", "b")), BaseType::kFixed);
  EXPECT_EQ(fixed.nq, 1);
  EXPECT_TRUE(std::isinf(fixed.upper_position_limit(0)));
}

TEST(Loader, MissingFile) {
  try {
    loadModelFromUrdfFile("/nonexistent/dir/robot.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/robot.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(Loader, DirectoryIsNotAUrdf) {
  try {
    loadModelFromUrdfFile(::testing::TempDir());
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
}

TEST(Loader, MalformedXmlReportsLine) {
  expectError("<?xml version=\"1.0\"?>\n<robot name=\"r\">\n<link name=\"a\">\n</robot>\n",
              {"malformed XML", ":3:", "link"});
  // The same through the file loader names the path.
  const std::string path = ::testing::TempDir() + "/model_malformed.urdf";
  {
    std::ofstream(path)
        << "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\">\n</robot>";
  }
  try {
    loadModelFromUrdfFile(path);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Loader, NotARobot) {
  expectError("<?xml version=\"1.0\"?>\n<world/>\n", {"<robot>"});
}

TEST(Loader, UnknownAndUnsupportedJointTypes) {
  expectError(robot(link("a") + link("b") + joint("j1", "hinge", "a", "b")),
              {"j1", "unknown joint type 'hinge'", ":5:"});
  expectError(robot(link("a") + link("b") + joint("float", "floating", "a", "b")),
              {"float", "unsupported", "floating"});
  expectError(robot(link("a") + link("b") + joint("pl", "planar", "a", "b")),
              {"pl", "unsupported", "planar"});
}

TEST(Loader, MassProblems) {
  const std::string neg = inertial({.mass = "-1"});
  expectError(robot(link("a") + link("b", neg) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "negative mass", ":4:"});
  // A moving body without mass (no <inertial>) makes M singular.
  expectError(robot(link("a") + link("b", "") + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "zero mass", "j1"});
  // ... even if massless links are merged into it by fixed joints.
  expectError(robot(link("a") + link("b", "") + link("c", "") + joint("j1", "revolute", "a", "b") +
                    joint("f", "fixed", "b", "c")),
              {"link 'b'", "zero mass"});
  expectError(robot(link("a", "") + link("b") + joint("j1", "revolute", "a", "b")),
              {"link 'a'", "(root)", "zero mass"});
  const std::string zero_mass_inertia = inertial({.mass = "0"});
  expectError(robot(link("a") + link("b", zero_mass_inertia) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "zero mass"});
}

TEST(Loader, InertiaProblems) {
  const std::string indefinite = inertial({.ixy = "0.2"});
  expectError(robot(link("a") + link("b", indefinite) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "not positive definite"});
  const std::string zero = inertial({.ixx = "0", .iyy = "0", .izz = "0"});
  expectError(robot(link("a", zero) + link("b") + joint("j1", "revolute", "a", "b")),
              {"link 'a'", "not positive definite"});
  const std::string triangle = inertial({.izz = "0.5"});
  expectError(robot(link("a") + link("b", triangle) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "triangle inequality"});
}

TEST(Loader, TreeStructureProblems) {
  // Two roots.
  expectError(robot(link("a") + link("b") + link("c") + joint("j1", "revolute", "a", "b")),
              {"several root links", "'a'", "'c'"});
  // A link with two parents (closed chain).
  expectError(robot(link("a") + link("b") + link("c") + joint("j1", "revolute", "a", "b") +
                    joint("j2", "revolute", "a", "c") + joint("j3", "revolute", "b", "c")),
              {"j3", "already has parent joint 'j2'", "loop"});
  // A cycle detached from the root.
  expectError(robot(link("a") + link("b") + link("c") + joint("j1", "revolute", "b", "c") +
                    joint("j2", "revolute", "c", "b")),
              {"loop"});
  // Missing links.
  expectError(robot(link("a") + joint("j1", "revolute", "a", "ghost")),
              {"j1", "child link 'ghost' does not exist"});
  expectError(robot(link("a") + link("b") + joint("j1", "revolute", "nobody", "b")),
              {"j1", "parent link 'nobody'"});
  expectError(robot(link("a") + link("a")), {"duplicate link name 'a'"});
  expectError(robot(link("a") + link("b") + link("c") + joint("j", "revolute", "a", "b") +
                    joint("j", "revolute", "b", "c")),
              {"duplicate joint 'j'"});
  expectError(robot(""), {"no <link>"});
}

TEST(Loader, JointValueProblems) {
  // Zero axis.
  expectError(
      robot(
          link("a") + link("b") +
          "<joint name=\"j1\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 0\"/>"
          "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"),
      {"j1"});
  // Inverted limits.
  expectError(
      robot(
          link("a") + link("b") +
          "<joint name=\"j1\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"1 0 0\"/>"
          "<limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/></joint>"),
      {"j1", "lower limit"});
  // Revolute without limits: urdfdom's reason is passed through.
  expectError(robot(link("a") + link("b") +
                    "<joint name=\"j1\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis "
                    "xyz=\"1 0 0\"/></joint>"),
              {"j1"});
  // Not-a-number values.
  expectError(robot(link("a") + link("b") + joint("j1", "revolute", "a", "b", "<origin xyz=\"0 zero 0\"/>")),
              {"urdfdom"});
}

TEST(Loader, NonFiniteInertial) {
  const std::string nan_mass = inertial({.mass = "nan"});
  expectError(robot(link("a") + link("b", nan_mass) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "mass 'nan' is not a finite number", ":4:"});
  const std::string inf_inertia = inertial({.ixx = "inf"});
  expectError(robot(link("a") + link("b", inf_inertia) + joint("j1", "revolute", "a", "b")),
              {"link 'b'", "ixx 'inf' is not a finite number"});
  expectError(robot(link("a") + link("b", "<inertial><inertia ixx=\"1\"/></inertial>") +
                    joint("j1", "revolute", "a", "b")),
              {"link 'b'", "without <mass"});
}

TEST(StateCheck, NamesTheOffendingEntry) {
  const Model m =
      loadModelFromUrdfString(robot(link("a") + link("b") + joint("elbow", "revolute", "a", "b")));
  Eigen::VectorXd q = neutral(m), v = Eigen::VectorXd::Zero(m.nv);
  EXPECT_EQ(describeInvalidState(m, q, v), "");
  q(7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(describeInvalidState(m, q, v).find("joint 'elbow'"), std::string::npos);
  q = neutral(m);
  v(4) = std::numeric_limits<double>::infinity();
  EXPECT_NE(describeInvalidState(m, q, v).find("base angular velocity y"), std::string::npos);
  v.setZero();
  q(6) = 2.0;
  EXPECT_NE(describeInvalidState(m, q, v).find("quaternion"), std::string::npos);
  EXPECT_NE(describeInvalidState(m, Eigen::VectorXd::Zero(3), v).find("nq = 8"), std::string::npos);
}

}  // namespace
}  // namespace toro::model::testing
