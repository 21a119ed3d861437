// A serial chain (chain.h) from a URDF file, read with urdfdom.
//
// The chain runs from the URDF's root link (the fixed base) to one tip link:
// the given `tip`, or, when empty, the one leaf of a tree without branches.
// Joints on the way may be revolute, continuous (revolute without position
// limits), prismatic or fixed; origins may carry rpy, axes any direction,
// <inertial> frames rpy. A fixed joint's child is merged into the body it is
// fixed to: its mass added, its centre of mass and inertia moved there with
// the parallel-axis rule, and the frames composed into the next joint's
// origin. Links hanging off the chain by fixed joints only are merged the same
// way (they move with their body); anything hanging off the fixed base is
// ignored (it cannot move the chain).
//
// Errors throw RobotError naming the file, the URDF element and, when known,
// its line:
//  - malformed XML (line and column from the XML parser) or a URDF that
//    urdfdom rejects (urdfdom's own console messages, captured);
//  - a branching tree without a tip (the branches and the leaves to choose
//    from), an unknown tip;
//  - a floating, planar or mimic joint on the chain, a moving joint off it
//    (a branch beyond the base or beyond the tip), a zero axis;
//  - a moving link without <inertial> (nor any link fixed to it), a
//    non-positive mass, an inertia that is not positive semi-definite or
//    breaks the triangle inequality.
#pragma once

#include <stdexcept>
#include <string>

#include "scaratune/model/chain.h"

namespace scaratune {

class RobotError : public std::runtime_error {
 public:
  // what(): "<file>:<line>: <element>: <message>", parts that are empty or 0 left out.
  RobotError(const std::string& file, const std::string& element, const std::string& message, int line = 0);

  const std::string& file() const { return file_; }
  const std::string& element() const { return element_; }  // e.g. "joint 'elbow'"
  const std::string& message() const { return message_; }
  int line() const { return line_; }  // 1-based, 0 when unknown

 private:
  std::string file_;
  std::string element_;
  std::string message_;
  int line_;
};

// Reads the file at `path` (errors name it as given).
Chain ReadUrdfChain(const std::string& path, const std::string& tip = "");

// How many files ReadUrdfChain has opened in this process (all threads): a
// study's robot is read once, not once per uncertainty sample or candidate
// (the study reader caches it; tests count with this).
long UrdfFilesRead();

// The same from the text of a URDF; `file` names it in errors.
Chain ParseUrdfChain(const std::string& xml, const std::string& tip = "", const std::string& file = "<string>");

}  // namespace scaratune
