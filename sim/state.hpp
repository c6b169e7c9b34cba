// The mutable state of a ring: particle positions and velocities at one instant.
#pragma once

#include <Eigen/Core>

namespace ringjump {

// Columns are particles, counterclockwise; rows are x (horizontal) and y (height above ground).
using Points = Eigen::Matrix2Xd;

struct RingState {
    Points position;  // m
    Points velocity;  // m/s
    double time_s = 0;

    [[nodiscard]] int particles() const { return static_cast<int>(position.cols()); }
};

}  // namespace ringjump
