// URDF loading: structural checks on the XML (tinyxml2, for line numbers and file order), numeric
// values through urdfdom, then the body tree with fixed joints merged.
#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "toro/model/model.hpp"

namespace toro::model {
namespace {

struct XmlLink {
  std::string name;
  int line = 0;
};
struct XmlJoint {
  std::string name, type, parent, child;
  int line = 0;
};

class ErrorContext {
 public:
  explicit ErrorContext(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(int line, const std::string& what) const {
    std::ostringstream os;
    os << source_ << ":";
    if (line > 0) os << line << ":";
    os << " " << what;
    throw ModelError(os.str());
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

// Collects urdfdom's console_bridge error messages so that its rejection reason reaches our error.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

struct ScopedCapture {
  CaptureHandler handler;
  ScopedCapture() { console_bridge::useOutputHandler(&handler); }
  ~ScopedCapture() { console_bridge::restorePreviousOutputHandler(); }
  ScopedCapture(const ScopedCapture&) = delete;
  ScopedCapture& operator=(const ScopedCapture&) = delete;
};

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

bool finite(const Eigen::Isometry3d& t) {
  return t.matrix().allFinite();
}

struct Builder {
  const ErrorContext& ctx;
  const urdf::ModelInterface& urdf;
  const std::map<std::string, int>& link_line;
  const std::map<std::string, std::vector<const XmlJoint*>>& children;  // file order
  Model& model;
  // Per body accumulators: Σ m, Σ m c, Σ (R I Rᵀ + m (|c|² 1 - c cᵀ)) about the body origin.
  std::vector<double> acc_mass;
  std::vector<Eigen::Vector3d> acc_mc;
  std::vector<Eigen::Matrix3d> acc_inertia_origin;
  std::map<std::string, Frame> frames;

  int newBody(int parent, const std::string& link_name, const Eigen::Isometry3d& placement, JointType type,
              const Eigen::Vector3d& axis) {
    model.parent.push_back(parent);
    model.body_names.push_back(link_name);
    model.joint_placement.push_back(placement);
    model.joint_type.push_back(type);
    model.joint_axis.push_back(axis);
    acc_mass.push_back(0.0);
    acc_mc.push_back(Eigen::Vector3d::Zero());
    acc_inertia_origin.push_back(Eigen::Matrix3d::Zero());
    return static_cast<int>(model.parent.size()) - 1;
  }

  void addLinkInertia(const urdf::Link& link, int body, const Eigen::Isometry3d& X_body_link) {
    const int line = link_line.at(link.name);
    if (!link.inertial) return;  // massless link
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "'";
    if (!std::isfinite(in.mass)) ctx.fail(line, where + ": mass is not finite");
    if (in.mass < 0.0) ctx.fail(line, where + ": negative mass " + std::to_string(in.mass));
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Isometry3d X_link_com = toIsometry(in.origin);
    if (!I.allFinite() || !finite(X_link_com)) ctx.fail(line, where + ": inertial values are not finite");
    if (in.mass == 0.0) {
      if (!I.isZero(0.0)) ctx.fail(line, where + ": non-zero inertia tensor with zero mass");
      return;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    const Eigen::Vector3d l = eig.eigenvalues();  // ascending
    if (!(l(0) > 0.0)) {
      std::ostringstream os;
      os << where << ": inertia tensor is not positive definite (principal moments " << l.transpose() << ")";
      ctx.fail(line, os.str());
    }
    const double tol = 1e-9 * l.sum();
    if (l(0) + l(1) < l(2) - tol) {
      std::ostringstream os;
      os << where << ": inertia tensor violates the triangle inequality (principal moments " << l.transpose()
         << "), not a physical rigid body";
      ctx.fail(line, os.str());
    }
    const Eigen::Isometry3d X = X_body_link * X_link_com;
    const Eigen::Vector3d c = X.translation();
    const Eigen::Matrix3d R = X.linear();
    const size_t b = static_cast<size_t>(body);
    acc_mass[b] += in.mass;
    acc_mc[b] += in.mass * c;
    acc_inertia_origin[b] +=
        R * I * R.transpose() + in.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }

  // Depth-first walk; movable joints open a new body, fixed joints merge into `body`.
  void visit(const std::string& link_name, int body, const Eigen::Isometry3d& X_body_link) {
    const urdf::LinkConstSharedPtr link = urdf.getLink(link_name);
    frames[link_name] = Frame{link_name, body, X_body_link};
    addLinkInertia(*link, body, X_body_link);
    const auto it = children.find(link_name);
    if (it == children.end()) return;
    for (const XmlJoint* xj : it->second) {
      const urdf::JointConstSharedPtr joint = urdf.getJoint(xj->name);
      const int line = xj->line;
      const std::string where = "joint '" + xj->name + "'";
      const Eigen::Isometry3d origin = toIsometry(joint->parent_to_joint_origin_transform);
      if (!finite(origin)) ctx.fail(line, where + ": origin is not finite");
      const Eigen::Isometry3d X_body_joint = X_body_link * origin;
      if (joint->type == urdf::Joint::FIXED) {
        visit(xj->child, body, X_body_joint);
        continue;
      }
      Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
      if (!axis.allFinite() || axis.norm() < 1e-9)
        ctx.fail(line, where + ": joint axis is zero or not finite");
      axis.normalize();
      const JointType type =
          joint->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      const double inf = std::numeric_limits<double>::infinity();
      double lower = -inf, upper = inf, velocity = inf, effort = inf;
      if (joint->limits) {
        velocity = joint->limits->velocity;
        effort = joint->limits->effort;
        if (joint->type != urdf::Joint::CONTINUOUS) {
          lower = joint->limits->lower;
          upper = joint->limits->upper;
        }
      } else if (joint->type != urdf::Joint::CONTINUOUS) {
        ctx.fail(line, where + ": <limit> is required for a " + xj->type + " joint");
      }
      if (std::isnan(lower) || std::isnan(upper) || std::isnan(velocity) || std::isnan(effort))
        ctx.fail(line, where + ": limit is NaN");
      if (lower > upper)
        ctx.fail(line, where + ": lower limit " + std::to_string(lower) + " > upper limit " +
                           std::to_string(upper));
      if (velocity < 0.0 || effort < 0.0) ctx.fail(line, where + ": negative velocity or effort limit");
      const int child_body = newBody(body, xj->child, X_body_joint, type, axis);
      model.joint_names.push_back(xj->name);
      lims.push_back({lower, upper, velocity, effort});
      visit(xj->child, child_body, Eigen::Isometry3d::Identity());
    }
  }
  struct Limits {
    double lower, upper, velocity, effort;
  };
  std::vector<Limits> lims;
};

// The URDF's structure as tinyxml2 reads it (line numbers, file order); `children` and `roots` point
// into `joints` and `links`.
struct XmlStructure {
  std::vector<XmlLink> links;
  std::vector<XmlJoint> joints;
  std::map<std::string, int> link_line;
  std::map<std::string, std::vector<const XmlJoint*>> children;  // file order
  std::vector<const XmlLink*> roots;
};

// Numeric inertial values are checked here, where the line is known (urdfdom's own parser may
// silently map unparsable numbers).
void checkInertialNumbers(const tinyxml2::XMLElement* inertial, const char* name, const ErrorContext& ctx) {
  const auto check = [&](const tinyxml2::XMLElement* el, const char* attr, const char* what) {
    const char* text = el ? el->Attribute(attr) : nullptr;
    if (!text) return;
    double value = 0.0;
    if (el->QueryDoubleAttribute(attr, &value) != tinyxml2::XML_SUCCESS || !std::isfinite(value))
      ctx.fail(el->GetLineNum(),
               std::string("link '") + name + "': " + what + " '" + text + "' is not a finite number");
  };
  const tinyxml2::XMLElement* mass = inertial->FirstChildElement("mass");
  if (!mass || !mass->Attribute("value"))
    ctx.fail(inertial->GetLineNum(), std::string("link '") + name + "': <inertial> without <mass value=...>");
  check(mass, "value", "mass");
  const tinyxml2::XMLElement* inertia = inertial->FirstChildElement("inertia");
  for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) check(inertia, a, a);
}

void readLinks(const tinyxml2::XMLElement* robot, const ErrorContext& ctx, XmlStructure& s) {
  for (const tinyxml2::XMLElement* e = robot->FirstChildElement("link"); e;
       e = e->NextSiblingElement("link")) {
    const char* name = e->Attribute("name");
    if (!name || !*name) ctx.fail(e->GetLineNum(), "<link> without a name");
    if (s.link_line.count(name)) ctx.fail(e->GetLineNum(), std::string("duplicate link name '") + name + "'");
    s.link_line[name] = e->GetLineNum();
    s.links.push_back({name, e->GetLineNum()});
    if (const tinyxml2::XMLElement* inertial = e->FirstChildElement("inertial"))
      checkInertialNumbers(inertial, name, ctx);
  }
  if (s.links.empty()) ctx.fail(robot->GetLineNum(), "no <link> in <robot>");
}

void readJoints(const tinyxml2::XMLElement* robot, const ErrorContext& ctx, XmlStructure& s) {
  std::map<std::string, int> joint_line;
  for (const tinyxml2::XMLElement* e = robot->FirstChildElement("joint"); e;
       e = e->NextSiblingElement("joint")) {
    XmlJoint j;
    j.line = e->GetLineNum();
    const char* name = e->Attribute("name");
    if (!name || !*name) ctx.fail(j.line, "<joint> without a name");
    j.name = name;
    const std::string where = "joint '" + j.name + "'";
    if (joint_line.count(j.name)) ctx.fail(j.line, "duplicate " + where);
    const char* type = e->Attribute("type");
    j.type = type ? type : "";
    if (j.type == "floating" || j.type == "planar")
      ctx.fail(j.line, where + ": unsupported joint type '" + j.type +
                           "' (supported: revolute, continuous, prismatic, fixed)");
    if (j.type != "revolute" && j.type != "continuous" && j.type != "prismatic" && j.type != "fixed")
      ctx.fail(j.line, where + ": unknown joint type '" + j.type +
                           "' (supported: revolute, continuous, prismatic, fixed)");
    const tinyxml2::XMLElement* p = e->FirstChildElement("parent");
    const tinyxml2::XMLElement* c = e->FirstChildElement("child");
    if (!p || !p->Attribute("link")) ctx.fail(j.line, where + ": missing <parent link=...>");
    if (!c || !c->Attribute("link")) ctx.fail(j.line, where + ": missing <child link=...>");
    j.parent = p->Attribute("link");
    j.child = c->Attribute("link");
    if (!s.link_line.count(j.parent))
      ctx.fail(j.line, where + ": parent link '" + j.parent + "' does not exist");
    if (!s.link_line.count(j.child))
      ctx.fail(j.line, where + ": child link '" + j.child + "' does not exist");
    if (j.parent == j.child)
      ctx.fail(j.line, where + ": parent and child are the same link '" + j.child + "'");
    joint_line[j.name] = j.line;
    s.joints.push_back(j);
  }
}

// The tree of links and joints: one parent joint per link, one root, every link reachable from it.
void linkTree(const ErrorContext& ctx, XmlStructure& s) {
  std::map<std::string, const XmlJoint*> parent_joint;
  for (const XmlJoint& j : s.joints) {
    const auto it = parent_joint.find(j.child);
    if (it != parent_joint.end())
      ctx.fail(j.line, "joint '" + j.name + "': link '" + j.child + "' already has parent joint '" +
                           it->second->name + "' (line " + std::to_string(it->second->line) +
                           "): kinematic loop, only trees are supported");
    parent_joint[j.child] = &j;
    s.children[j.parent].push_back(&j);
  }
  for (const XmlLink& l : s.links)
    if (!parent_joint.count(l.name)) s.roots.push_back(&l);
  if (s.roots.size() > 1) {
    std::string names;
    for (const XmlLink* r : s.roots)
      names += (names.empty() ? "'" : ", '") + r->name + "' (line " + std::to_string(r->line) + ")";
    ctx.fail(s.roots[1]->line, "several root links (links without a parent joint): " + names);
  }
  if (s.roots.empty())
    ctx.fail(s.links.front().line, "no root link: every link has a parent joint (kinematic loop)");
  // With a unique parent per link and one root, a link not reachable from the root sits on a cycle.
  std::map<std::string, bool> seen;
  std::vector<std::string> stack{s.roots[0]->name};
  while (!stack.empty()) {
    const std::string l = stack.back();
    stack.pop_back();
    seen[l] = true;
    const auto it = s.children.find(l);
    if (it != s.children.end())
      for (const XmlJoint* j : it->second) stack.push_back(j->child);
  }
  for (const XmlLink& l : s.links)
    if (!seen.count(l.name))
      ctx.fail(l.line, "link '" + l.name + "' is on a kinematic loop (not reachable from root '" +
                           s.roots[0]->name + "')");
}

// ---- 1. XML structure (line numbers, file order) ----
void readXmlStructure(const std::string& xml, const ErrorContext& ctx, XmlStructure& s) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    ctx.fail(doc.ErrorLineNum(), std::string("malformed XML: ") + doc.ErrorStr());
  }
  const tinyxml2::XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Name()) != "robot")
    ctx.fail(robot ? robot->GetLineNum() : 0, "root element must be <robot>");
  readLinks(robot, ctx, s);
  readJoints(robot, ctx, s);
  linkTree(ctx, s);
}

// ---- 2. values through urdfdom ----
urdf::ModelInterfaceSharedPtr parseWithUrdfdom(const std::string& xml, const ErrorContext& ctx) {
  ScopedCapture capture;
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) {
    ctx.fail(0, "urdfdom rejected the model: " + (capture.handler.messages.empty()
                                                      ? std::string("(no reason given)")
                                                      : capture.handler.messages));
  }
  return urdf;
}

// The sizes, joint limits and body inertias of `model` from the walk of `b`.
void finishModel(const Builder& b, const XmlStructure& s, const ErrorContext& ctx, Model& model) {
  model.nbodies = static_cast<int>(model.parent.size());
  model.njoints = model.nbodies - 1;
  model.nq = model.baseNq() + model.njoints;
  model.nv = model.baseNv() + model.njoints;
  const auto n = static_cast<Eigen::Index>(model.njoints);
  model.lower_position_limit.resize(n);
  model.upper_position_limit.resize(n);
  model.velocity_limit.resize(n);
  model.effort_limit.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto& l = b.lims[static_cast<size_t>(j)];
    model.lower_position_limit(j) = l.lower;
    model.upper_position_limit(j) = l.upper;
    model.velocity_limit(j) = l.velocity;
    model.effort_limit(j) = l.effort;
  }
  model.total_mass = 0.0;
  for (int body = 0; body < model.nbodies; ++body) {
    const auto k = static_cast<size_t>(body);
    const double m = b.acc_mass[k];
    if (!(m > 0.0)) {
      const std::string& ln = model.body_names[k];
      ctx.fail(
          s.link_line.at(ln),
          "body of link '" + ln + "'" +
              (body == 0 ? std::string(" (root)") : " (moved by joint '" + model.joint_names[k - 1] + "')") +
              " has zero mass (with the links merged into it by fixed joints); every moving body needs mass");
    }
    const Eigen::Vector3d c = b.acc_mc[k] / m;
    model.body_mass.push_back(m);
    model.body_com.push_back(c);
    model.body_inertia.push_back(b.acc_inertia_origin[k] -
                                 m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose()));
    model.total_mass += m;
  }
  for (const XmlLink& l : s.links) model.frames.push_back(b.frames.at(l.name));
}

Model buildModel(const std::string& xml, BaseType base_type, const ErrorContext& ctx) {
  XmlStructure s;
  readXmlStructure(xml, ctx, s);
  const urdf::ModelInterfaceSharedPtr urdf = parseWithUrdfdom(xml, ctx);

  // ---- 3. bodies ----
  Model model;
  model.name = urdf->getName();
  model.base_type = base_type;
  Builder b{ctx, *urdf, s.link_line, s.children, model, {}, {}, {}, {}, {}};
  b.newBody(-1, s.roots[0]->name, Eigen::Isometry3d::Identity(), JointType::kRevolute,
            Eigen::Vector3d::UnitZ());
  b.visit(s.roots[0]->name, 0, Eigen::Isometry3d::Identity());
  finishModel(b, s, ctx, model);
  return model;
}

}  // namespace

int Model::findFrame(const std::string& frame_name) const {
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i].name == frame_name) return static_cast<int>(i);
  return -1;
}
int Model::findJoint(const std::string& joint_name) const {
  for (size_t i = 0; i < joint_names.size(); ++i)
    if (joint_names[i] == joint_name) return static_cast<int>(i);
  return -1;
}
int Model::frameId(const std::string& frame_name) const {
  const int i = findFrame(frame_name);
  if (i < 0) throw ModelError("model '" + name + "': no frame (link) named '" + frame_name + "'");
  return i;
}
int Model::jointId(const std::string& joint_name) const {
  const int i = findJoint(joint_name);
  if (i < 0) throw ModelError("model '" + name + "': no movable joint named '" + joint_name + "'");
  return i;
}

Model loadModelFromUrdfString(const std::string& urdf_xml, BaseType base_type,
                              const std::string& source_name) {
  return buildModel(urdf_xml, base_type, ErrorContext(source_name));
}

Model loadModelFromUrdfFile(const std::string& path, BaseType base_type) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw ModelError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open URDF file (missing or unreadable)");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ModelError(path + ": error while reading URDF file");
  return buildModel(ss.str(), base_type, ErrorContext(path));
}

}  // namespace toro::model
