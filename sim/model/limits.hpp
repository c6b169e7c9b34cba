// The limits on the work one request may ask for, stated once: each is an InputError naming
// the limit when passed (README, "Exit codes and limits").
#pragma once

#include <algorithm>
#include <thread>

namespace ringjump {

// Most particles in a ring: 64 x 64, far beyond where the apex has converged (N = 128), and
// small enough that every check on a shape stays fast.
inline constexpr int kMaxParticles = 4096;
// Most time steps one run may take (its longest simulated time over its step): at the default
// step a run of 2 s is 1.3e5 steps; 5e7 steps of N = 64 is minutes of work.
inline constexpr double kMaxSteps = 5e7;
// Least stored energy a shape may be asked for (above the circle's zero): below it the rise is
// rounding, and the conversion M g dh / dU a ratio of noise. The paper's level 1 is 4.4e-2 J.
inline constexpr double kMinStoredEnergy_J = 1e-5;
// Most threads a command starts: more than 4 per core only adds contention (and a request for
// 100000 would exhaust the system). Larger requests are capped, not refused.
inline constexpr int kMaxWorkerThreadsPerCore = 4;
inline constexpr int kMaxWorkerThreads = 256;
// Largest input file read (64 MiB): a study's full design of 1e6 runs, or 4096 coordinates,
// is a few tens of MB at most; a bigger file is not one of ours.
inline constexpr long long kMaxInputFileBytes = 64LL << 20;

// The thread count to use for a request (0: the runtime's default, returned as 0).
inline int capped_threads(int requested) {
    if (requested <= 0) return requested;
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    return std::min({requested, kMaxWorkerThreadsPerCore * cores, kMaxWorkerThreads});
}

}  // namespace ringjump
