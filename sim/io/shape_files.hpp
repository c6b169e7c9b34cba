// Shapes as files: particle coordinates and traced outlines read from CSV, a shape written.
#pragma once

#include <string>

#include <ringjump/sim/model/points.hpp>
#include <ringjump/sim/shapes/outline.hpp>

namespace ringjump {

// Reads coordinates (header `x,y`, one point a line), at most `max_points` of them (InputError
// naming `limit_name` beyond). Throws InputError naming the file and line for anything malformed.
Points read_coordinates_csv(const std::string& path, int max_points, const std::string& limit_name);
// Reads particle coordinates (header `x,y`, one particle a line, metres, counterclockwise), 8
// to kMaxParticles of them. Returns the raw points.
Points read_shape_csv(const std::string& path);

// Reads a file of outline coordinates (header x,y, as read_shape_csv, up to kMaxOutlinePoints
// rows) as they are; read_outline_csv also cleans them (clean_outline) in `units`.
Points read_outline_points(const std::string& path);
Outline read_outline_csv(const std::string& path, const std::string& units);

void write_shape_csv(const std::string& path, const Points& x);

}  // namespace ringjump
