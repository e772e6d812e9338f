#pragma once

// The furniture catalogue: colour names with their RGB values, and the shape of every object
// class as boxes inside its bounding box.
//
// A part is given in the object's unit box: x (width) and y (depth) in [-0.5, 0.5], z (height)
// in [0, 1]; the object's back is at -y, its front (the side a person uses) at +y. The mesher
// scales parts by the object's size and places them with its pose.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace navbridge::bridge::worldgen {

struct ColourDef {
  const char* name;
  float r, g, b;  ///< linear RGB in [0, 1].
};

/// Every colour name objects may have, in a fixed order.
const std::vector<ColourDef>& colourTable();

/// The RGB value of a colour name (mid grey for an unknown name).
Eigen::Vector3f colourRgb(const std::string& name);

struct Part {
  Eigen::Vector3d lo;  ///< in the unit box.
  Eigen::Vector3d hi;
};

/// The parts of an object class (one box filling the unit box for classes without a shape).
const std::vector<Part>& partsOf(const std::string& label);

}  // namespace navbridge::bridge::worldgen
