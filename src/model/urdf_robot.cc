#include "scaratune/model/urdf_robot.h"

#include <cmath>
#include <sstream>

namespace scaratune {

void MergeRigidBody(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia, BodyInertia* body) {
  const double m = body->mass + mass;
  const Eigen::Vector3d c = (body->mass * body->com + mass * com) / m;
  const auto shift = [](double mass_k, const Eigen::Vector3d& d) {
    return Eigen::Matrix3d(mass_k * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  body->inertia = body->inertia + shift(body->mass, body->com - c) + inertia + shift(mass, com - c);
  body->mass = m;
  body->com = c;
}

bool AddPayload(const Payload& payload, Chain* chain, std::string* error, std::string* field) {
  const auto fail = [&](const char* at, const std::string& why) {
    *error = why;
    if (field) *field = at;
    return false;
  };
  if (chain->bodies.empty()) return fail("link", "the chain has no moving body to carry a payload");
  const std::string& link = payload.link.empty() ? chain->tip_link : payload.link;
  int body = -1;
  for (std::size_t i = 0; i < chain->bodies.size(); ++i) {
    if (chain->bodies[i].link == link) body = static_cast<int>(i);
  }
  // The tip link's frame in the last body's (fixed links on the way merged).
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  if (body < 0 && link == chain->tip_link) {
    body = chain->dof() - 1;
    R = chain->tip_rotation;
    p = chain->tip_translation;
  }
  if (body < 0) {
    std::string links;
    for (const std::string& name : chain->LinkNames()) links += "'" + name + "', ";
    return fail("link", "unknown link '" + link + "': a payload goes on a moving link (" + links + "or the tip '" +
                            chain->tip_link + "')");
  }
  if (!(payload.mass > 0.0) || !std::isfinite(payload.mass)) {
    std::ostringstream m;
    m << payload.mass;
    return fail("mass", "a payload's mass must be positive and finite, got " + m.str());
  }
  if (!payload.com.allFinite()) return fail("com", "a payload's centre of mass must be finite");
  std::string why;
  if (!CheckRotationalInertia(payload.inertia, /*definite=*/false, &why)) return fail("inertia", "payload " + why);
  MergeRigidBody(payload.mass, R * payload.com + p, R * payload.inertia * R.transpose(),
                 &chain->bodies[static_cast<std::size_t>(body)]);
  return true;
}

}  // namespace scaratune
