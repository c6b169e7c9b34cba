// Reports of a run as files and JSON: the outcome as `simulate --json` prints it, the recording's
// CSV files, a thread-held shape's hold and a resampled outline's report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include <ringjump/sim/run/simulate.hpp>
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/shapes/threads.hpp>

namespace ringjump {

// The outcome as the JSON object `ringjump simulate --json` prints (keys in the README).
nlohmann::ordered_json outcome_json(const Outcome& outcome);
// Whether the outcome's conversion means anything: below the floor of stored energy
// (kMinStoredEnergy_J) the energy is the rounding of a circle's, and a ratio over it is noise, so
// the conversion is written as null (a note in text), never as a number.
bool conversion_reported(const Outcome& outcome);

// Writes series.csv and frames.csv into `directory` (created if needed).
void write_recording(const std::string& directory, const Recording& recording);

// {"knot_m": [x, y], "length_factor": s, "threads": [{at, particle, length_m, tension_N}, ...]}
nlohmann::ordered_json hold_json(const ThreadHold& hold);

// The report of a resampled outline (README, "Traced outlines"): points_in, points_used, ...
nlohmann::ordered_json resample_json(const ResampleReport& report);

}  // namespace ringjump
