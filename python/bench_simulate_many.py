"""Speed-up of simulate_many on 2 threads over 1, for 24 scenes (the paper's 12, twice), best of
three runs each, measured in one process. Usage: PYTHONPATH=build/python /usr/bin/python3
python/bench_simulate_many.py"""
import time

import ringjump

scenes = [{"shape": s, "level": l} for s in ("cap", "cup", "peanut", "dish") for l in (1, 2, 3)] * 2


def best_time(threads):
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        ringjump.simulate_many(scenes, threads=threads)
        best = min(best, time.perf_counter() - start)
    return best


one, two = best_time(1), best_time(2)
print(f"24 scenes: {one:.3f} s on 1 thread, {two:.3f} s on 2; speed-up {one / two:.2f}")
