// A robot from its URDF as the plant (or the controller's model) of a study:
// the serial chain (chain.h) with a payload merged into one of its links, and
// gravity. Immutable once built and shared (std::shared_ptr<const UrdfRobot>)
// by the plant options, the controller model and every closed loop that
// simulates it; the dynamics are rigid_body_dynamics.h's.
//
// Today's simulator is 2-joint (Vec2 states and torques), so a study takes a
// robot of exactly 2 moving joints (MakeUrdfRobot says so otherwise).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scaratune/model/chain.h"
#include "scaratune/model/planar_pair.h"

namespace scaratune {

// A rigid body fixed to a link of the chain: mass m (kg), centre of mass c
// (m, in the link's URDF frame) and rotational inertia Ī_c about c (kg·m²,
// link axes). Zero inertia is a point mass.
struct Payload {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  std::string link;  // a moving body's link or the tip link; "" = the tip link
};

// New numbers for the body that a moving link's joint moves (the link with the
// links fixed to it merged, body frame = the link's URDF frame), replacing the
// URDF's: a study's "links" block. What is absent keeps the URDF's numbers.
struct LinkInertial {
  std::optional<double> mass;               // kg
  std::optional<Eigen::Vector3d> com;       // m, the link's frame
  std::optional<Eigen::Matrix3d> inertia;   // kg·m², about the centre of mass, link axes
};

struct UrdfRobot {
  std::string file;  // as the study gives it (relative to the study file)
  std::string tip;   // the tip link asked for; "" = the one leaf
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  // a_g, m/s², root frame
  std::optional<Payload> payload;
  std::map<std::string, LinkInertial> links;  // by moving link's name, as the study gives them
  // The bodies with the links' numbers, before the payload (what `resolve` writes as "links").
  std::vector<BodyInertia> link_bodies;
  Chain chain;  // as read, with the links' numbers and the payload merged
  // The chain's closed form if it is a planar pair (planar_pair.h): the closed
  // loop then takes M, C and g from it. Set by the study reader; a robot
  // without it (one built by hand) takes the recursive algorithms.
  std::optional<PlanarPair> planar_pair;
};

// Adds a body of mass m, centre of mass c and inertia Ī_c (about c, body
// axes; all in the body's frame) to `body` by the parallel-axis rule:
//   m' = m_b + m,  c' = (m_b c_b + m c) / m',
//   Ī' = Ī_b + m_b (|d_b|² 1 − d_b d_bᵀ) + Ī_c + m (|d|² 1 − d dᵀ),  d_b = c_b − c', d = c − c'.
// The URDF reader merges fixed links with it.
void MergeRigidBody(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia, BodyInertia* body);

// The chain with the payload merged into the body its link moves with (the
// tip link's frame is the last body's through chain.tip_rotation/translation).
// False for a payload that breaks a rule, with *field "link", "mass", "com" or
// "inertia" and the reason in *error: a link that is neither a moving body's
// nor the tip, a mass that is not positive and finite, a non-finite centre of
// mass, an inertia that is not symmetric positive semi-definite or breaks the
// triangle inequality.
bool AddPayload(const Payload& payload, Chain* chain, std::string* error, std::string* field);

// The chain with each of `links`' numbers in place of its body's. False for
// one that breaks a rule, with the link's name in *link, "mass", "com",
// "inertia" or "" (the link itself) in *field and the reason in *error: a
// name that is no moving link's, a mass that is not positive and finite, a
// non-finite centre of mass, an inertia that is not symmetric positive
// definite or breaks the triangle inequality.
bool SetLinkInertials(const std::map<std::string, LinkInertial>& links, Chain* chain, std::string* error,
                      std::string* link, std::string* field);

}  // namespace scaratune
