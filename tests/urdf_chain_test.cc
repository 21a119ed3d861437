// Tests of urdf.h: the shipped robots read as their files say; fixed joints
// merged by the parallel-axis rule (against hand-computed closed forms);
// frames composed; branches and tips; and every bad input with its message,
// file and line.
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace urdf_chain_test {

std::string RobotPath(const std::string& name) { return std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/" + name; }

// A link with a box-like inertial at `xyz`.
std::string Link(const std::string& name, double mass = 1.0, const std::string& xyz = "0.1 0 0",
                 const std::string& inertia = "ixx=\"0.001\" iyy=\"0.0015\" izz=\"0.002\"") {
  return "  <link name=\"" + name + "\"><inertial><origin xyz=\"" + xyz + "\"/><mass value=\"" + std::to_string(mass) +
         "\"/><inertia " + inertia + " ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n";
}

std::string Joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, const std::string& origin = "xyz=\"0 0 0\"",
                  const std::string& extra = "<axis xyz=\"0 0 1\"/>") {
  return "  <joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" +
         child + "\"/><origin " + origin + "/>" + extra + "</joint>\n";
}

std::string Robot(const std::string& body) { return "<robot name=\"test\">\n  <link name=\"base\"/>\n" + body + "</robot>\n"; }

// The RobotError of parsing `xml` (fails the test if it parses).
RobotError ErrorOf(const std::string& xml, const std::string& tip = "") {
  try {
    ParseUrdfChain(xml, tip, "bad.urdf");
  } catch (const RobotError& e) {
    EXPECT_EQ(e.file(), "bad.urdf");
    EXPECT_EQ(std::string(e.what()).rfind("bad.urdf", 0), 0u) << e.what();
    return e;
  }
  ADD_FAILURE() << "no RobotError";
  return RobotError("", "", "");
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "\"" << part << "\" not in: " << text;
}

TEST(UrdfChain, ReadsThePaperScara) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  EXPECT_EQ(chain.name, "paper_scara");
  EXPECT_EQ(chain.root_link, "base_link");
  EXPECT_EQ(chain.tip_link, "link2");
  EXPECT_EQ(chain.JointNames(), (std::vector<std::string>{"joint1", "joint2"}));
  EXPECT_EQ(chain.LinkNames(), (std::vector<std::string>{"link1", "link2"}));
  EXPECT_EQ(chain.joints[0].origin_translation, Eigen::Vector3d(0, 0, 0.1));
  EXPECT_EQ(chain.joints[1].origin_translation, Eigen::Vector3d(0.2, 0, 0));
  EXPECT_EQ(chain.joints[1].axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(chain.bodies[1].mass, 0.6);
  EXPECT_EQ(chain.bodies[1].com, Eigen::Vector3d(0.02505, 0.021125, 0));
  EXPECT_EQ(chain.bodies[1].inertia(2, 2), 0.028695739125);
  for (const ChainJoint& joint : chain.joints) {  // continuous, no <limit>
    EXPECT_EQ(joint.type, JointType::kRevolute);
    EXPECT_TRUE(std::isinf(joint.limits.lower) && std::isinf(joint.limits.upper) &&
                std::isinf(joint.limits.effort) && std::isinf(joint.limits.velocity));
  }
}

TEST(UrdfChain, KeepsLimitsAndNormalisesAxes) {
  const Chain planar = ReadUrdfChain(RobotPath("planar3.urdf"));
  EXPECT_EQ(planar.joints[0].axis, Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(planar.joints[0].limits.lower, -3.14159);
  EXPECT_EQ(planar.joints[0].limits.upper, 3.14159);
  EXPECT_EQ(planar.joints[0].limits.effort, 60.0);
  EXPECT_EQ(planar.joints[0].limits.velocity, 3.0);
  EXPECT_EQ(planar.tip_link, "tool");
  EXPECT_EQ(planar.tip_translation, Eigen::Vector3d(0.25, 0, 0));
  const Chain chain = ParseUrdfChain(Robot(Joint("j", "prismatic", "base", "a", "xyz=\"0 0 0\"",
                                                 "<axis xyz=\"0 3 4\"/><limit lower=\"-0.2\" upper=\"0.3\" "
                                                 "effort=\"50\" velocity=\"0.5\"/><dynamics damping=\"2\" friction=\"0.5\"/>") +
                                           Link("a")));
  EXPECT_EQ(chain.joints[0].type, JointType::kPrismatic);
  EXPECT_LT((chain.joints[0].axis - Eigen::Vector3d(0, 0.6, 0.8)).norm(), 1e-16);
  EXPECT_EQ(chain.joints[0].damping, 2.0);
  EXPECT_EQ(chain.joints[0].friction, 0.5);
}

// Link a (1 kg at (0.1, 0, 0), diag(0.001, 0.0015, 0.002)) carries link b on a
// fixed joint at (0.3, 0, 0) turned π/2 about z; b is 2 kg at (0, 0.1, 0) of
// its own frame, i.e. at (0.2, 0, 0) of a's, with diag(0.001, 0.003, 0.004),
// i.e. diag(0.003, 0.001, 0.004) in a's axes. By hand: m = 3 kg,
// c = (1/6, 0, 0) m; about c, Ixx = 0.004, Iyy = Izz − 0.0035 = 0.0091667 and
// Izz = 0.002 + 0.004 + 1 (1/15)² + 2 (1/30)² = 0.0126667 kg·m²; about the
// joint axis z, M = 0.002 + 0.1² + 0.004 + 2 × 0.2² = 0.096 kg·m².
TEST(UrdfChain, FixedJointsMergeByTheParallelAxisRule) {
  const std::string xml = Robot(Joint("j", "continuous", "base", "a") + Link("a") +
                                Joint("fix", "fixed", "a", "b", "xyz=\"0.3 0 0\" rpy=\"0 0 1.5707963267948966\"", "") +
                                Link("b", 2.0, "0 0.1 0", "ixx=\"0.001\" iyy=\"0.003\" izz=\"0.004\""));
  const Chain chain = ParseUrdfChain(xml);
  ASSERT_EQ(chain.dof(), 1);
  const BodyInertia& body = chain.bodies[0];
  EXPECT_EQ(body.merged_links, std::vector<std::string>{"b"});
  EXPECT_DOUBLE_EQ(body.mass, 3.0);
  EXPECT_LT((body.com - Eigen::Vector3d(1.0 / 6, 0, 0)).norm(), 1e-16);
  const Eigen::Matrix3d expected = Eigen::Vector3d(0.004, 0.0126666666666667 - 0.0035, 0.0126666666666667).asDiagonal();
  EXPECT_LT((body.inertia - expected).cwiseAbs().maxCoeff(), 1e-15) << body.inertia;
  const JointMatrix<double> M = MassMatrix(chain, JointVector<double>(JointVector<double>::Constant(1, 0.4)));
  EXPECT_NEAR(M(0, 0), 0.096, 1e-15);
  EXPECT_EQ(chain.tip_link, "b");
  EXPECT_LT((chain.tip_rotation - Eigen::Matrix3d(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))).norm(), 1e-15);
}

// A fixed link between two moving joints: the second joint's origin is the
// two origins composed.
TEST(UrdfChain, FixedLinksBetweenJointsComposeTheOrigins) {
  const std::string xml =
      Robot(Joint("j1", "continuous", "base", "a") + Link("a") +
            Joint("fix", "fixed", "a", "mid", "xyz=\"0.1 0 0\" rpy=\"0 0 0.5\"", "") + "  <link name=\"mid\"/>\n" +
            Joint("j2", "continuous", "mid", "b", "xyz=\"0.2 0 0\" rpy=\"0.3 0 0\"") + Link("b"));
  const Chain chain = ParseUrdfChain(xml);
  ASSERT_EQ(chain.dof(), 2);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((chain.joints[1].origin_translation - (Eigen::Vector3d(0.1, 0, 0) + Rz * Eigen::Vector3d(0.2, 0, 0))).norm(), 1e-16);
  EXPECT_LT((chain.joints[1].origin_rotation - Rz * Rx).norm(), 1e-15);
  EXPECT_EQ(chain.bodies[0].merged_links, std::vector<std::string>{"mid"});
  EXPECT_EQ(chain.bodies[0].mass, 1.0);  // "mid" has no <inertial>
}

TEST(UrdfChain, TheFlangeIsMergedIntoTheSecondLink) {
  const Chain plain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  const Chain flange = ReadUrdfChain(RobotPath("scara_flange.urdf"));
  EXPECT_EQ(flange.tip_link, "tool0");
  EXPECT_EQ(flange.bodies[1].merged_links, (std::vector<std::string>{"flange", "tool0"}));
  EXPECT_DOUBLE_EQ(flange.bodies[1].mass, 0.7);
  // The flange's COM is at (0.25, 0, −0.055) of link 2 (its frame turned by π about x).
  const Eigen::Vector3d expected_com = (0.6 * plain.bodies[1].com + 0.1 * Eigen::Vector3d(0.25, 0, -0.055)) / 0.7;
  EXPECT_LT((flange.bodies[1].com - expected_com).norm(), 1e-16);
  EXPECT_LT((flange.tip_translation - Eigen::Vector3d(0.25, 0, -0.07)).norm(), 1e-16);
}

// Off the chain: fixed links move with their body (merged); anything off the
// fixed base is ignored; a moving joint off a moving body is an error.
TEST(UrdfChain, BranchesAndTips) {
  const std::string arm = Joint("j1", "continuous", "base", "a") + Link("a") +
                          Joint("sensor_joint", "fixed", "a", "sensor", "xyz=\"0 0.2 0\"", "") +
                          Link("sensor", 0.5, "0 0 0") + Joint("j2", "continuous", "a", "b") + Link("b");
  const RobotError no_tip = ErrorOf(Robot(arm));
  ExpectContains(no_tip.what(), "link 'a'");
  ExpectContains(no_tip.what(), "the tree branches here (joint 'j2' to link 'b', joint 'sensor_joint' to link 'sensor')");
  ExpectContains(no_tip.what(), "choose a tip among the leaf links 'b', 'sensor'");
  const Chain chain = ParseUrdfChain(Robot(arm), "b");
  ASSERT_EQ(chain.dof(), 2);
  EXPECT_EQ(chain.bodies[0].merged_links, std::vector<std::string>{"sensor"});
  EXPECT_DOUBLE_EQ(chain.bodies[0].mass, 1.5);
  EXPECT_LT((chain.bodies[0].com - Eigen::Vector3d(0.1 / 1.5, 0.1 / 1.5, 0)).norm(), 1e-16);

  const std::string two_arms = arm + Joint("k1", "continuous", "base", "c") + Link("c");
  EXPECT_EQ(ParseUrdfChain(Robot(two_arms), "c").JointNames(), std::vector<std::string>{"k1"});

  const RobotError moving_branch = ErrorOf(Robot(arm + Joint("j3", "revolute", "a", "d", "xyz=\"0 0 0\"",
                                                             "<axis xyz=\"1 0 0\"/><limit effort=\"1\" velocity=\"1\"/>") +
                                                 Link("d")),
                                           "b");
  ExpectContains(moving_branch.what(), "joint 'j3': a revolute joint off the chain from the root to the tip 'b', on link 'a'");
  EXPECT_GT(moving_branch.line(), 0);

  const RobotError middle_tip = ErrorOf(Robot(arm), "a");
  ExpectContains(middle_tip.what(), "joint 'j2': a continuous joint beyond the tip 'a'");
}

TEST(UrdfChain, BadInputIsNamedWithFileElementAndLine) {
  // Line 4 closes <link> with </joint>.
  RobotError e = ErrorOf("<robot name=\"x\">\n  <link name=\"base\"/>\n  <link name=\"a\">\n  </joint>\n</robot>\n");
  EXPECT_EQ(e.element(), "XML");
  EXPECT_EQ(e.line(), 4);
  ExpectContains(e.what(), "bad.urdf:4: XML: Error reading end tag.");

  e = ErrorOf(Robot(Joint("j", "continuous", "base", "missing") + Link("a")));
  ExpectContains(e.what(), "urdfdom rejects the URDF");
  ExpectContains(e.what(), "missing");

  // Lines: 1 <robot>, 2 base, 3 the joint.
  e = ErrorOf(Robot(Joint("free", "floating", "base", "a") + Link("a")));
  ExpectContains(e.what(), "bad.urdf:3: joint 'free': a floating joint");
  e = ErrorOf(Robot(Joint("flat", "planar", "base", "a") + Link("a")));
  ExpectContains(e.what(), "bad.urdf:3: joint 'flat': a planar joint");

  e = ErrorOf(Robot(Joint("j", "continuous", "base", "a") + "  <link name=\"a\"/>\n"));
  ExpectContains(e.what(), "bad.urdf:4: link 'a': moves with joint 'j' but has no <inertial>");

  for (const char* mass : {"0", "-1"}) {
    e = ErrorOf(Robot(Joint("j", "continuous", "base", "a") + Link("a", std::stod(mass))));
    ExpectContains(e.what(), "link 'a': mass");
    ExpectContains(e.what(), std::string("mass ") + mass + " kg (or none given): a mass must be positive");
  }

  e = ErrorOf(Robot(Joint("j", "continuous", "base", "a") +
                    Link("a", 1.0, "0 0 0", "ixx=\"0.001\" iyy=\"0.001\" izz=\"0.003\"")));
  ExpectContains(e.what(), "bad.urdf:4: link 'a': inertia breaks the triangle inequality");

  e = ErrorOf(Robot(Joint("j", "continuous", "base", "a") + Link("a")), "hand");
  ExpectContains(e.what(), "tip 'hand': no link of that name; the leaf links are 'a'");

  e = ErrorOf(Robot(Joint("j", "continuous", "base", "a", "xyz=\"0 0 0\"", "<axis xyz=\"0 0 0\"/>") + Link("a")));
  ExpectContains(e.what(), "bad.urdf:3: joint 'j': the axis has zero length");

  // urdfdom reads an <inertial> without <mass> as 0 kg.
  e = ErrorOf(Robot(Joint("j", "continuous", "base", "a") +
                    "  <link name=\"a\"><inertial><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" "
                    "iyz=\"0\"/></inertial></link>\n"));
  ExpectContains(e.what(), "bad.urdf:4: link 'a': mass 0 kg (or none given)");

  e = ErrorOf(Robot(Joint("j1", "continuous", "base", "a") + Link("a") +
                    Joint("j2", "continuous", "a", "b", "xyz=\"0 0 0\"", "<axis xyz=\"0 0 1\"/><mimic joint=\"j1\"/>") +
                    Link("b")));
  ExpectContains(e.what(), "joint 'j2': mimics joint 'j1'");

  e = ErrorOf(Robot(Joint("j", "fixed", "base", "a", "xyz=\"0 0 0\"", "") + Link("a")));
  ExpectContains(e.what(), "no revolute, continuous or prismatic joint");

  try {
    ReadUrdfChain("/nonexistent/arm.urdf");
    ADD_FAILURE() << "no RobotError";
  } catch (const RobotError& error) {
    EXPECT_EQ(std::string(error.what()), "/nonexistent/arm.urdf: cannot open the file");
  }
}

}  // namespace urdf_chain_test
}  // namespace scaratune
