// Tests of chain.h: Chain::IsValid names each broken rule; the inertia check
// accepts the boundary cases of real bodies (a lamina) and rejects what no
// body has; cast<U>() keeps every number and name.
#include <string>

#include <Eigen/Geometry>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/chain.h"

namespace scaratune {
namespace chain_test {

// Two revolute joints, written by hand (not read from a file).
Chain TwoLinkChain() {
  Chain chain;
  chain.name = "two_link";
  for (int i = 0; i < 2; ++i) {
    ChainJoint joint;
    joint.name = "joint" + std::to_string(i + 1);
    joint.axis = Eigen::Vector3d(0.0, 0.6, 0.8);
    joint.origin_rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
    joint.origin_translation = Eigen::Vector3d(0.2, 0.0, 0.1);
    chain.joints.push_back(joint);
    BodyInertia body;
    body.link = "link" + std::to_string(i + 1);
    body.mass = 1.5;
    body.com = Eigen::Vector3d(0.1, 0.0, 0.0);
    body.inertia = Eigen::Vector3d(0.001, 0.004, 0.0045).asDiagonal();
    chain.bodies.push_back(body);
  }
  return chain;
}

std::string Why(const Chain& chain) {
  std::string error;
  EXPECT_FALSE(chain.IsValid(&error));
  return error;
}

TEST(ChainTest, AValidChainPasses) {
  std::string error;
  EXPECT_TRUE(TwoLinkChain().IsValid(&error)) << error;
}

TEST(ChainTest, EachBrokenRuleIsNamed) {
  const auto expect = [](const Chain& chain, const std::string& part) {
    const std::string why = Why(chain);
    EXPECT_NE(why.find(part), std::string::npos) << why;
  };
  expect(Chain(), "no moving joint");
  Chain c = TwoLinkChain();
  c.bodies.pop_back();
  expect(c, "2 joints but 1 bodies");
  c = TwoLinkChain();
  c.joints[1].axis = Eigen::Vector3d(0.0, 0.0, 1.1);
  expect(c, "joint 'joint2': axis (0, 0, 1.1) is not a unit vector");
  c = TwoLinkChain();
  c.joints[0].origin_rotation(0, 0) = 2.0;
  expect(c, "joint 'joint1': origin rotation is not a rotation");
  c = TwoLinkChain();
  c.joints[0].limits.lower = 1.0;
  c.joints[0].limits.upper = -1.0;
  expect(c, "joint 'joint1': lower limit above the upper one");
  for (double mass : {0.0, -1.0, std::nan("")}) {
    c = TwoLinkChain();
    c.bodies[1].mass = mass;
    expect(c, "link 'link2': mass");
  }
  c = TwoLinkChain();
  c.bodies[0].inertia(0, 1) = 1e-4;
  expect(c, "link 'link1': inertia is not symmetric");
  c = TwoLinkChain();
  c.bodies[0].inertia(0, 0) = -0.001;
  expect(c, "link 'link1': inertia is not positive definite");
  c = TwoLinkChain();
  c.bodies[0].inertia(0, 0) = 0.0;  // a rod along x, but then Iyy must equal Izz
  expect(c, "link 'link1': inertia is not positive definite");
  c = TwoLinkChain();
  c.bodies[1].inertia = Eigen::Vector3d(0.001, 0.002, 0.0031).asDiagonal();
  expect(c, "link 'link2': inertia breaks the triangle inequality");
}

// The triangle inequality is judged on principal moments: the same tensor
// turned off its principal axes gives the same verdict.
TEST(ChainTest, InertiaCheckUsesPrincipalMoments) {
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const auto turned = [&](double a, double b, double c) {
    return Eigen::Matrix3d(Q * Eigen::Vector3d(a, b, c).asDiagonal() * Q.transpose());
  };
  std::string error;
  EXPECT_TRUE(CheckRotationalInertia(turned(1.0, 2.0, 3.0), true, &error)) << error;  // a lamina: 1 + 2 = 3
  EXPECT_FALSE(CheckRotationalInertia(turned(1.0, 2.0, 3.001), true, &error));
  EXPECT_NE(error.find("triangle inequality"), std::string::npos) << error;
  EXPECT_TRUE(CheckRotationalInertia(turned(0.0, 0.0, 0.0), false, &error)) << error;  // a point mass
  EXPECT_FALSE(CheckRotationalInertia(turned(0.0, 0.0, 0.0), true, &error));
}

TEST(ChainTest, CastKeepsNumbersAndNames) {
  using Jet = ceres::Jet<double, 3>;
  const Chain chain = TwoLinkChain();
  const ChainTpl<Jet> cast = chain.cast<Jet>();
  ASSERT_EQ(cast.dof(), 2);
  EXPECT_EQ(cast.JointNames(), chain.JointNames());
  EXPECT_EQ(cast.LinkNames(), chain.LinkNames());
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(cast.bodies[i].mass.a, chain.bodies[i].mass);
    EXPECT_TRUE(cast.bodies[i].mass.v.isZero());
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(cast.joints[i].axis(r).a, chain.joints[i].axis(r));
      EXPECT_EQ(cast.joints[i].origin_translation(r).a, chain.joints[i].origin_translation(r));
      EXPECT_EQ(cast.bodies[i].com(r).a, chain.bodies[i].com(r));
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(cast.joints[i].origin_rotation(r, c).a, chain.joints[i].origin_rotation(r, c));
        EXPECT_EQ(cast.bodies[i].inertia(r, c).a, chain.bodies[i].inertia(r, c));
      }
    }
  }
}

}  // namespace chain_test
}  // namespace scaratune
