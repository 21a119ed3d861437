// The robot fields of a plant block and an object "controller_model":
//   "robot": "arm.urdf" (relative to the study file), "gravity": [gx, gy, gz]
//   (m/s², the root link's frame; default [0, 0, -9.81]), "tip": "link"
//   (optional), "payload": {"mass", "com", "inertia", "link"}, "links":
//   {"<moving link>": {"mass", "com", "inertia"}} (new numbers for its body).
#include "study/spec_blocks.h"

#include <sys/stat.h>

#include <map>
#include <mutex>
#include <tuple>

#include "scaratune/core/files.h"
#include "scaratune/model/urdf.h"
#include "scaratune/model/urdf_robot.h"

namespace scaratune {

using nlohmann::json;

namespace {

// The chain of the URDF at `path` (as opened) to `tip`, read once per file in
// a process: every uncertainty sample and tuning candidate parses its study
// document again, and a payload merged into a copy (ReadRobot) is all that
// differs. Keyed by the file's identity (device, inode) and the tip, and
// valid while the file's size and modification time are those it was read
// with (a file changed since is read again). Errors are not cached:
// ReadUrdfChain throws them on every call.
std::shared_ptr<const Chain> CachedUrdfChain(const std::string& path, const std::string& tip) {
  struct ::stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::make_shared<const Chain>(ReadUrdfChain(path, tip));
  struct Entry {
    off_t size;
    struct timespec mtime;
    std::shared_ptr<const Chain> chain;
  };
  static std::mutex mutex;
  static std::map<std::tuple<dev_t, ino_t, std::string>, Entry> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  Entry& entry = cache[{st.st_dev, st.st_ino, tip}];
  if (!entry.chain || entry.size != st.st_size || entry.mtime.tv_sec != st.st_mtim.tv_sec ||
      entry.mtime.tv_nsec != st.st_mtim.tv_nsec) {
    entry.chain.reset();  // a read that throws leaves no stale chain
    entry.chain = std::make_shared<const Chain>(ReadUrdfChain(path, tip));
    entry.size = st.st_size;
    entry.mtime = st.st_mtim;
  }
  return entry.chain;
}

// URDF's order: ixx, ixy, ixz, iyy, iyz, izz.
Eigen::Matrix3d InertiaFromJson(const JsonReader& r, const json& j, const std::string& p) {
  const std::array<double, 6> i = r.Array<6>(j, p, [&](const json& v, const std::string& q) { return r.Number(v, q); });
  Eigen::Matrix3d inertia;
  inertia << i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5];
  return inertia;
}

json InertiaJson(const Eigen::Matrix3d& I) { return {I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2)}; }

Payload ReadPayload(const JsonReader& r, const json& j, const std::string& p) {
  r.CheckObject(j, p, {"mass", "com", "inertia", "link"});
  const auto number = [&](const json& v, const std::string& q) { return r.Number(v, q); };
  Payload payload;
  if (!JsonReader::Has(j, "mass")) r.Fail(p + "/mass", "missing; expected the payload's mass in kg");
  payload.mass = r.Number(j["mass"], p + "/mass");
  if (JsonReader::Has(j, "com")) {
    const std::array<double, 3> c = r.Array<3>(j["com"], p + "/com", number);
    payload.com = Eigen::Vector3d(c[0], c[1], c[2]);
  }
  if (JsonReader::Has(j, "inertia")) payload.inertia = InertiaFromJson(r, j["inertia"], p + "/inertia");
  if (JsonReader::Has(j, "link")) payload.link = r.String(j["link"], p + "/link");
  return payload;
}

// "links": {"<name>": {"mass", "com", "inertia"}}, merged over `links` (a
// scenario's plant starts from the study's).
void ReadLinks(const JsonReader& r, const json& j, const std::string& p, std::map<std::string, LinkInertial>* links) {
  if (!j.is_object()) r.Fail(p, "expected an object of moving links' names, got " + j.dump());
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string q = p + "/" + PointerToken(it.key());
    const json& v = it.value();
    r.CheckObject(v, q, {"mass", "com", "inertia"});
    LinkInertial& link = (*links)[it.key()];
    if (JsonReader::Has(v, "mass")) link.mass = r.Number(v["mass"], q + "/mass");
    if (JsonReader::Has(v, "com")) {
      const std::array<double, 3> c =
          r.Array<3>(v["com"], q + "/com", [&](const json& x, const std::string& at) { return r.Number(x, at); });
      link.com = Eigen::Vector3d(c[0], c[1], c[2]);
    }
    if (JsonReader::Has(v, "inertia")) link.inertia = InertiaFromJson(r, v["inertia"], q + "/inertia");
  }
}

// Every body's numbers, so that each is a pointer target of the uncertainty block.
json LinksJson(const std::vector<BodyInertia>& bodies) {
  json j = json::object();
  for (const BodyInertia& b : bodies) {
    j[b.link] = {{"mass", b.mass}, {"com", {b.com(0), b.com(1), b.com(2)}}, {"inertia", InertiaJson(b.inertia)}};
  }
  return j;
}

json PayloadJson(const Payload& payload) {
  json j = {{"mass", payload.mass},
            {"com", {payload.com(0), payload.com(1), payload.com(2)}},
            {"inertia", InertiaJson(payload.inertia)}};
  if (!payload.link.empty()) j["link"] = payload.link;
  return j;
}

}  // namespace

bool HasRobotFields(const json& j) {
  for (const char* key : {"robot", "gravity", "tip", "payload", "links"}) {
    if (JsonReader::Has(j, key)) return true;
  }
  return false;
}

std::shared_ptr<const UrdfRobot> ReadRobot(const JsonReader& r, const json& j, const std::string& p,
                                           const UrdfRobot* base) {
  UrdfRobot robot;
  if (base) {
    robot.file = base->file;
    robot.tip = base->tip;
    robot.gravity = base->gravity;
    robot.payload = base->payload;
    robot.links = base->links;
  }
  if (JsonReader::Has(j, "robot")) {
    robot.file = r.String(j["robot"], p + "/robot");
    if (robot.file.empty()) r.Fail(p + "/robot", "expected the path of a URDF file, got \"\"");
  } else if (!base) {
    const char* key = JsonReader::Has(j, "gravity") ? "gravity"
                      : JsonReader::Has(j, "tip")   ? "tip"
                      : JsonReader::Has(j, "links") ? "links"
                                                    : "payload";
    r.Fail(p + "/" + key, std::string("\"") + key + "\" belongs to a robot: the block needs a \"robot\" (a URDF file)");
  }
  if (JsonReader::Has(j, "gravity")) {
    const std::array<double, 3> g =
        r.Array<3>(j["gravity"], p + "/gravity", [&](const json& v, const std::string& q) { return r.Number(v, q); });
    robot.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
  }
  if (JsonReader::Has(j, "tip")) robot.tip = r.String(j["tip"], p + "/tip");
  if (JsonReader::Has(j, "payload")) robot.payload = ReadPayload(r, j["payload"], p + "/payload");
  if (JsonReader::Has(j, "links")) ReadLinks(r, j["links"], p + "/links", &robot.links);
  // Where a URDF error is reported: the robot's own key if given here, else the block.
  const std::string at = JsonReader::Has(j, "robot") ? p + "/robot" : p;
  try {
    robot.chain = *CachedUrdfChain(PathBeside(r.file(), robot.file), robot.tip);
  } catch (const RobotError& e) {
    r.Fail(at, e.what());
  }
  if (robot.chain.dof() != 2) {
    r.Fail(at, robot.file + ": the robot has " + std::to_string(robot.chain.dof()) +
                   " moving joints; studies take 2 (n-joint studies are not yet supported)");
  }
  if (!robot.links.empty()) {
    std::string error, link, field;
    if (!SetLinkInertials(robot.links, &robot.chain, &error, &link, &field)) {
      // The field's pointer where this block gives it, else the link's, else the block's.
      const std::string pl = p + "/links", pk = pl + "/" + PointerToken(link);
      const bool here = JsonReader::Has(j, "links") && j["links"].contains(link);
      r.Fail(!here ? pl : !field.empty() && JsonReader::Has(j["links"][link], field.c_str()) ? pk + "/" + field : pk,
             robot.file + ": " + error);
    }
  }
  robot.link_bodies = robot.chain.bodies;
  if (robot.payload) {
    std::string error, field;
    if (!AddPayload(*robot.payload, &robot.chain, &error, &field)) {
      const std::string pp = p + "/payload";
      // The field's pointer where the file gives it, else the payload block's.
      r.Fail(JsonReader::Has(j, "payload") && JsonReader::Has(j["payload"], field.c_str()) ? pp + "/" + field : pp,
             error);
    }
  }
  robot.planar_pair = FindPlanarPair(robot.chain, robot.gravity);
  return std::make_shared<const UrdfRobot>(std::move(robot));
}

json RobotJson(const UrdfRobot& robot) {
  json j = {{"robot", robot.file}, {"gravity", {robot.gravity(0), robot.gravity(1), robot.gravity(2)}}};
  if (!robot.tip.empty()) j["tip"] = robot.tip;
  if (robot.payload) j["payload"] = PayloadJson(*robot.payload);
  j["links"] = LinksJson(robot.link_bodies);
  return j;
}

}  // namespace scaratune
