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

bool SetLinkInertials(const std::map<std::string, LinkInertial>& links, Chain* chain, std::string* error,
                      std::string* link, std::string* field) {
  for (const auto& entry : links) {
    const std::string& name = entry.first;  // named, not a structured binding: a lambda below captures it
    const LinkInertial& numbers = entry.second;
    const auto fail = [&](const char* at, const std::string& why) {
      *error = why;
      *link = name;
      *field = at;
      return false;
    };
    BodyInertia* body = nullptr;
    for (BodyInertia& b : chain->bodies) {
      if (b.link == name) body = &b;
    }
    if (!body) {
      std::string names;
      for (const std::string& n : chain->LinkNames()) names += (names.empty() ? "'" : ", '") + n + "'";
      return fail("", "unknown link '" + name + "': \"links\" takes the chain's moving links (" + names + ")");
    }
    if (numbers.mass) {
      if (!(*numbers.mass > 0.0) || !std::isfinite(*numbers.mass)) {
        std::ostringstream m;
        m << *numbers.mass;
        return fail("mass", "a link's mass must be positive and finite, got " + m.str());
      }
      body->mass = *numbers.mass;
    }
    if (numbers.com) {
      if (!numbers.com->allFinite()) return fail("com", "a link's centre of mass must be finite");
      body->com = *numbers.com;
    }
    if (numbers.inertia) {
      std::string why;
      if (!CheckRotationalInertia(*numbers.inertia, /*definite=*/true, &why)) return fail("inertia", "link " + why);
      body->inertia = *numbers.inertia;
    }
  }
  return true;
}

}  // namespace scaratune
