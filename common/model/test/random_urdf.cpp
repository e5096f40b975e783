#include "random_urdf.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>
#include <vector>

namespace toro::model::testing {
namespace {

std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string build(std::uint32_t seed, const RandomUrdfOptions& o, const std::set<std::string>& force_fixed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  const int n =
      o.min_joints + static_cast<int>(rng() % static_cast<unsigned>(o.max_joints - o.min_joints + 1));
  std::ostringstream links, joints;
  auto rand_unit = [&] {
    Eigen::Vector3d a(u(rng), u(rng), u(rng));
    while (a.norm() < 0.1) a = Eigen::Vector3d(u(rng), u(rng), u(rng));
    return Eigen::Vector3d(a.normalized());
  };
  auto inertial = [&](double mass) {
    // Principal moments satisfying the triangle inequality, random principal axes.
    const double a = 0.01 + 0.1 * u01(rng), b = 0.01 + 0.1 * u01(rng);
    const double c = std::abs(a - b) + (a + b - std::abs(a - b)) * (0.05 + 0.9 * u01(rng));
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Eigen::Matrix3d I = mass * R * Eigen::Vector3d(a, b, c).asDiagonal() * R.transpose();
    std::ostringstream s;
    s << "    <inertial>\n      <origin xyz=\"" << num(0.1 * u(rng)) << " " << num(0.1 * u(rng)) << " "
      << num(0.1 * u(rng)) << "\" rpy=\"" << num(u(rng)) << " " << num(u(rng)) << " " << num(u(rng))
      << "\"/>\n"
      << "      <mass value=\"" << num(mass) << "\"/>\n"
      << "      <inertia ixx=\"" << num(I(0, 0)) << "\" ixy=\"" << num(I(0, 1)) << "\" ixz=\"" << num(I(0, 2))
      << "\" iyy=\"" << num(I(1, 1)) << "\" iyz=\"" << num(I(1, 2)) << "\" izz=\"" << num(I(2, 2)) << "\"/>\n"
      << "    </inertial>\n";
    return s.str();
  };
  links << "  <link name=\"link0\">\n" << inertial(2.0 + 5.0 * u01(rng)) << "  </link>\n";
  int next_link = 1;
  std::vector<int> parent_of(1, -1);
  for (int j = 0; j < n; ++j) {
    // Prefer extending recent links (long chains), sometimes branch from anywhere.
    const int nl = next_link;
    int parent = u01(rng) < 0.6 ? nl - 1 : static_cast<int>(rng() % static_cast<unsigned>(nl));
    const int child = next_link++;
    const std::string jname = "joint" + std::to_string(j);
    std::string type;
    const double r = u01(rng);
    if (force_fixed.count(jname) || r < o.fixed_fraction) {
      type = "fixed";
    } else if (r < o.fixed_fraction + o.prismatic_fraction) {
      type = "prismatic";
    } else if (r < o.fixed_fraction + o.prismatic_fraction + o.continuous_fraction) {
      type = "continuous";
    } else {
      type = "revolute";
    }
    // Draw every random number unconditionally so that forcing joints to fixed keeps the same tree.
    const double massless_draw = u01(rng);
    const std::string inertial_xml = inertial(0.3 + 3.0 * u01(rng));
    const bool massless =
        type == "fixed" && o.massless_fixed_leaves && massless_draw < 0.5 && !force_fixed.count(jname);
    links << "  <link name=\"link" << child << "\">\n"
          << (massless ? std::string() : inertial_xml) << "  </link>\n";
    const Eigen::Vector3d axis = rand_unit();
    joints << "  <joint name=\"" << jname << "\" type=\"" << type << "\">\n"
           << "    <parent link=\"link" << parent << "\"/>\n    <child link=\"link" << child << "\"/>\n"
           << "    <origin xyz=\"" << num(0.3 * u(rng)) << " " << num(0.3 * u(rng)) << " "
           << num(0.3 * u(rng)) << "\" rpy=\"" << num(3.0 * u(rng)) << " " << num(1.5 * u(rng)) << " "
           << num(3.0 * u(rng)) << "\"/>\n"
           << "    <axis xyz=\"" << num(axis.x()) << " " << num(axis.y()) << " " << num(axis.z()) << "\"/>\n";
    const double effort = 10 + 100 * u01(rng), velocity = 1 + 5 * u01(rng);
    if (type == "revolute" || type == "prismatic") {
      joints << "    <limit lower=\"-2\" upper=\"2\" effort=\"" << num(effort) << "\" velocity=\""
             << num(velocity) << "\"/>\n";
    }
    joints << "  </joint>\n";
    parent_of.push_back(parent);
  }
  // Joints are written before links on purpose in part of the cases: file order of joints matters,
  // link order only for frames.
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n<robot name=\"random_" << seed << "\">\n";
  if (seed % 2 == 0) {
    out << links.str() << joints.str();
  } else {
    out << joints.str() << links.str();
  }
  out << "</robot>\n";
  return out.str();
}

}  // namespace

std::string randomTreeUrdf(std::uint32_t seed, const RandomUrdfOptions& options) {
  return build(seed, options, {});
}

std::string randomTreeUrdfWithFixed(std::uint32_t seed, const std::string& csv,
                                    const RandomUrdfOptions& options) {
  std::set<std::string> names;
  std::stringstream ss(csv);
  std::string item;
  while (std::getline(ss, item, ',')) names.insert(item);
  return build(seed, options, names);
}

std::string toroUrdfPath() {
  return std::string(TORO_SOURCE_DIR_FOR_TESTS) + "/common/robot/toro.urdf";
}

}  // namespace toro::model::testing
