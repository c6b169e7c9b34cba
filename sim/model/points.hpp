// The coordinates of a ring's particles: columns are particles, counterclockwise; rows are x
// (horizontal) and y (height above the ground).
#pragma once

#include <Eigen/Core>

namespace ringjump {

using Points = Eigen::Matrix2Xd;

}  // namespace ringjump
