// urdf.h: a Chain from URDF text. Steps: CheckXml (line-numbered syntax
// errors) → ParseModel (urdfdom, its console messages captured) → PathToTip →
// ChainBuilder::Walk (fixed joints merged) → Chain::IsValid.
#include "scaratune/model/urdf.h"
#include "scaratune/model/urdf_robot.h"

#include <atomic>
#include <cmath>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

namespace scaratune {

namespace {

std::string Compose(const std::string& file, const std::string& element, const std::string& message, int line) {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line);
  if (!element.empty()) out += (out.empty() ? "" : ": ") + element;
  return out + (out.empty() ? "" : ": ") + message;
}

}  // namespace

RobotError::RobotError(const std::string& file, const std::string& element, const std::string& message, int line)
    : std::runtime_error(Compose(file, element, message, line)),
      file_(file),
      element_(element),
      message_(message),
      line_(line) {}

namespace {

// A rigid transform: axes R and origin p of a frame in its parent's.
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

Frame operator*(const Frame& a, const Frame& b) { return {a.R * b.R, a.R * b.p + a.p}; }

Frame ToFrame(const urdf::Pose& pose) {
  Frame f;
  const urdf::Rotation& r = pose.rotation;
  f.R = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  f.p = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return f;
}

std::string Quoted(const std::string& kind, const std::string& name) { return kind + " '" + name + "'"; }

// The URDF text, for the lines of its elements (urdfdom keeps none).
class Source {
 public:
  Source(std::string file, const std::string& xml) : file_(std::move(file)) { document_.Parse(xml.c_str()); }

  const std::string& file() const { return file_; }

  // Step 1: a syntax error with its line and column.
  void CheckXml() const {
    if (document_.Error()) {
      throw RobotError(file_, "XML",
                       std::string(document_.ErrorDesc()) + " (column " + std::to_string(document_.ErrorCol()) + ")",
                       document_.ErrorRow());
    }
    const TiXmlElement* robot = document_.RootElement();
    if (!robot || std::string(robot->Value()) != "robot") {
      throw RobotError(file_, "XML", "the root element is not <robot>", robot ? robot->Row() : 0);
    }
  }

  // The line of <kind name="name"> (0 if not found).
  int LineOf(const std::string& kind, const std::string& name) const {
    const TiXmlElement* robot = document_.RootElement();
    if (!robot) return 0;
    for (const TiXmlElement* e = robot->FirstChildElement(kind.c_str()); e; e = e->NextSiblingElement(kind.c_str())) {
      const char* n = e->Attribute("name");
      if (n && name == n) return e->Row();
    }
    return 0;
  }

  [[noreturn]] void Fail(const std::string& kind, const std::string& name, const std::string& message) const {
    throw RobotError(file_, Quoted(kind, name), message, LineOf(kind, name));
  }

 private:
  std::string file_;
  TiXmlDocument document_;
};

// urdfdom reports through console_bridge: collect its warnings and errors
// while it parses (one parse at a time, the handler being global).
class ConsoleCapture : public console_bridge::OutputHandler {
 public:
  ConsoleCapture() { console_bridge::useOutputHandler(this); }
  ~ConsoleCapture() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!text_.empty()) text_ += "; ";
    text_ += text;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// Step 2.
urdf::ModelInterfaceSharedPtr ParseModel(const Source& source, const std::string& xml) {
  static std::mutex console_mutex;
  const std::lock_guard<std::mutex> lock(console_mutex);
  ConsoleCapture capture;
  urdf::ModelInterfaceSharedPtr model;
  std::string thrown;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    thrown = e.what();
  }
  if (!model) {
    std::string why = capture.text();
    if (!thrown.empty()) why += (why.empty() ? "" : "; ") + thrown;
    throw RobotError(source.file(), "robot", "urdfdom rejects the URDF: " + (why.empty() ? "no reason given" : why));
  }
  return model;
}

std::vector<std::string> LeafLinks(const urdf::ModelInterface& model) {
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  std::vector<std::string> leaves;
  for (const auto& link : links) {
    if (link->child_joints.empty()) leaves.push_back(link->name);
  }
  return leaves;
}

std::string JoinQuoted(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "'" : ", '") + name + "'";
  return out;
}

// Step 3: the joints from the root to the tip (the given one, or the leaf of
// an unbranched tree).
std::vector<urdf::JointConstSharedPtr> PathToTip(const Source& source, const urdf::ModelInterface& model,
                                                 const std::string& tip) {
  urdf::LinkConstSharedPtr link;
  if (tip.empty()) {
    link = model.getRoot();
    while (!link->child_joints.empty()) {
      if (link->child_joints.size() > 1) {
        std::string branches;
        for (const auto& joint : link->child_joints) {
          branches += (branches.empty() ? "" : ", ") + Quoted("joint", joint->name) + " to " +
                      Quoted("link", joint->child_link_name);
        }
        source.Fail("link", link->name,
                    "the tree branches here (" + branches + "); choose a tip among the leaf links " +
                        JoinQuoted(LeafLinks(model)));
      }
      link = model.getLink(link->child_joints.front()->child_link_name);
    }
  } else {
    link = model.getLink(tip);
    if (!link) {
      throw RobotError(source.file(), Quoted("tip", tip),
                       "no link of that name; the leaf links are " + JoinQuoted(LeafLinks(model)));
    }
  }
  std::vector<urdf::JointConstSharedPtr> path;
  for (; link->parent_joint; link = model.getLink(link->parent_joint->parent_link_name)) {
    path.insert(path.begin(), link->parent_joint);
  }
  return path;
}

bool IsMoving(const urdf::Joint& joint) {
  return joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS ||
         joint.type == urdf::Joint::PRISMATIC;
}

const char* TypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

// Step 4: walks the path, making one body per moving joint and merging every
// link fixed to it.
class ChainBuilder {
 public:
  ChainBuilder(const Source& source, const urdf::ModelInterface& model) : source_(source), model_(model) {}

  Chain Walk(const std::vector<urdf::JointConstSharedPtr>& path) {
    chain_.name = model_.getName();
    chain_.root_link = model_.getRoot()->name;
    std::set<std::string> on_path{chain_.root_link};
    for (const auto& joint : path) on_path.insert(joint->child_link_name);
    Frame link_in_body;  // the current link's frame in the current body's (or the base's)
    for (const auto& joint : path) {
      CheckJointKind(*joint);
      const Frame origin = ToFrame(joint->parent_to_joint_origin_transform);
      if (IsMoving(*joint)) {
        AddJoint(*joint, link_in_body * origin);
        link_in_body = Frame();
      } else {
        link_in_body = link_in_body * origin;
      }
      const urdf::Link& child = *model_.getLink(joint->child_link_name);
      if (!chain_.bodies.empty()) MergeLink(child, link_in_body);
      MergeOffPath(child, link_in_body, on_path);
    }
    if (chain_.joints.empty()) {
      throw RobotError(source_.file(), "robot",
                       "no revolute, continuous or prismatic joint between the root link '" + chain_.root_link +
                           "' and the tip");
    }
    chain_.tip_link = path.back()->child_link_name;
    chain_.tip_rotation = link_in_body.R;
    chain_.tip_translation = link_in_body.p;
    CheckBodiesHaveMass();
    return chain_;
  }

 private:
  void CheckJointKind(const urdf::Joint& joint) const {
    if (!IsMoving(joint) && joint.type != urdf::Joint::FIXED) {
      source_.Fail("joint", joint.name,
                   std::string("a ") + TypeName(joint.type) +
                       " joint: a serial chain has revolute, continuous, prismatic or fixed joints only");
    }
    if (joint.mimic) {
      source_.Fail("joint", joint.name, "mimics joint '" + joint.mimic->joint_name + "': mimic joints are not supported");
    }
  }

  void AddJoint(const urdf::Joint& joint, const Frame& origin) {
    ChainJoint out;
    out.name = joint.name;
    out.type = joint.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
    const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
    if (!axis.allFinite() || !(axis.norm() > 1e-12)) source_.Fail("joint", joint.name, "the axis has zero length");
    out.axis = axis.normalized();
    out.origin_rotation = origin.R;
    out.origin_translation = origin.p;
    if (joint.limits) {
      if (joint.type != urdf::Joint::CONTINUOUS) {
        out.limits.lower = joint.limits->lower;
        out.limits.upper = joint.limits->upper;
      }
      out.limits.velocity = joint.limits->velocity;
      out.limits.effort = joint.limits->effort;
    }
    if (joint.dynamics) {
      out.damping = joint.dynamics->damping;
      out.friction = joint.dynamics->friction;
    }
    chain_.joints.push_back(out);
    BodyInertia body;
    body.link = joint.child_link_name;
    chain_.bodies.push_back(body);
    has_inertial_.push_back(false);
  }

  // Adds a link's <inertial> (link frame at `link_in_body`) to the last body:
  // m = Σ m_k, c = Σ m_k c_k / m, Ī_c = Σ (Ī_k + m_k (|d_k|² 1 − d_k d_kᵀ)), d_k = c_k − c.
  void MergeLink(const urdf::Link& link, const Frame& link_in_body) {
    BodyInertia& body = chain_.bodies.back();
    if (link.name != body.link) body.merged_links.push_back(link.name);
    if (!link.inertial) return;
    const urdf::Inertial& in = *link.inertial;
    if (!(in.mass > 0.0) || !std::isfinite(in.mass)) {
      std::ostringstream mass;
      mass << in.mass;
      source_.Fail("link", link.name, "mass " + mass.str() + " kg (or none given): a mass must be positive");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    std::string why;
    if (!CheckRotationalInertia(I, /*definite=*/false, &why)) source_.Fail("link", link.name, why);
    const Frame inertial_in_body = link_in_body * ToFrame(in.origin);
    const Eigen::Matrix3d I_k = inertial_in_body.R * I * inertial_in_body.R.transpose();
    const Eigen::Vector3d c_k = inertial_in_body.p;
    MergeRigidBody(in.mass, c_k, I_k, &body);
    has_inertial_.back() = true;
  }

  // Links hanging off `link` but not on the path: fixed subtrees move with
  // the current body and are merged into it; a moving joint there is an
  // error, unless it hangs off the fixed base (then it cannot move the chain).
  void MergeOffPath(const urdf::Link& link, const Frame& link_in_body, const std::set<std::string>& on_path) {
    for (const auto& joint : link.child_joints) {
      if (on_path.count(joint->child_link_name)) continue;
      if (chain_.bodies.empty()) continue;
      if (joint->type != urdf::Joint::FIXED) {
        const std::string tip = TipName(on_path);
        const std::string where = on_path.count(link.name) && link.name != tip
                                      ? "off the chain from the root to the tip '" + tip + "', on link '" + link.name + "'"
                                      : "beyond the tip '" + tip + "'";
        source_.Fail("joint", joint->name,
                     std::string("a ") + TypeName(joint->type) + " joint " + where +
                         ": a serial chain cannot carry it; choose another tip or make the joint fixed");
      }
      const Frame child_in_body = link_in_body * ToFrame(joint->parent_to_joint_origin_transform);
      const urdf::Link& child = *model_.getLink(joint->child_link_name);
      MergeLink(child, child_in_body);
      MergeOffPath(child, child_in_body, on_path);
    }
  }

  std::string TipName(const std::set<std::string>& on_path) const {
    // The path's deepest link: the one on the path without a child on it.
    for (const std::string& name : on_path) {
      const auto link = model_.getLink(name);
      bool has_child_on_path = false;
      for (const auto& joint : link->child_joints) has_child_on_path |= on_path.count(joint->child_link_name) > 0;
      if (!has_child_on_path) return name;
    }
    return "";
  }

  void CheckBodiesHaveMass() const {
    for (std::size_t i = 0; i < chain_.bodies.size(); ++i) {
      if (!has_inertial_[i]) {
        source_.Fail("link", chain_.bodies[i].link,
                     "moves with joint '" + chain_.joints[i].name +
                         "' but has no <inertial>, nor has any link fixed to it");
      }
    }
  }

  const Source& source_;
  const urdf::ModelInterface& model_;
  Chain chain_;
  std::vector<bool> has_inertial_;
};

}  // namespace

Chain ParseUrdfChain(const std::string& xml, const std::string& tip, const std::string& file) {
  const Source source(file, xml);
  source.CheckXml();
  const urdf::ModelInterfaceSharedPtr model = ParseModel(source, xml);
  const std::vector<urdf::JointConstSharedPtr> path = PathToTip(source, *model, tip);
  if (path.empty()) {
    throw RobotError(file, Quoted("link", model->getRoot()->name), "the tip is the root link: the chain has no joint",
                     source.LineOf("link", model->getRoot()->name));
  }
  Chain chain = ChainBuilder(source, *model).Walk(path);
  std::string why;
  if (!chain.IsValid(&why)) throw RobotError(file, "robot", why);
  return chain;
}

namespace {
std::atomic<long> files_read{0};
}  // namespace

long UrdfFilesRead() { return files_read.load(); }

Chain ReadUrdfChain(const std::string& path, const std::string& tip) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotError(path, "", "cannot open the file");
  ++files_read;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RobotError(path, "", "cannot read the file");
  return ParseUrdfChain(text.str(), tip, path);
}

}  // namespace scaratune
