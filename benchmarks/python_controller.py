"""What a controller written in Python costs a run, against the same law in C++.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python_controller.py [repetitions]

Pairs of runs (C++ `constant` then a Python controller returning the same zero voltages, at the
same sample time) on the rectangle, interleaved so that the machine's drift hits both alike:
- at the NMPC's 5 Hz: the Python run's extra wall time as a share of the run's (target <= 5 %);
- at 1 kHz: the extra time per call (us), i.e. the price of each crossing into Python.
Prints the median of each over the pairs, and every pair's figure.
"""
import statistics
import sys
import time

import numpy as np

import armsim


class Zero(armsim.Controller):
    def __init__(self, sample_time):
        self.sample_time = sample_time

    def compute(self, t, q, qdot):
        return np.zeros(len(q))


def wall(scene, controller, duration):
    start = time.perf_counter()
    result = armsim.run(scene, controller, duration=duration)
    elapsed = time.perf_counter() - start
    assert result.complete
    return elapsed, result


def pairs(sample_time, repetitions, duration):
    scene = armsim.load_scene("rectangle", **{"controllers.constant.sample_time_s": sample_time})
    out = []
    for _ in range(repetitions):
        cpp, a = wall(scene, "constant", duration)
        py, b = wall(scene, Zero(sample_time), duration)
        assert np.array_equal(a.series["q1"], b.series["q1"])  # the same law: the same run
        out.append((cpp, py, a.summary["controller_samples"]))
    return out


def main():
    repetitions = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    slow = pairs(0.2, repetitions, None)
    shares = [(py - cpp) / cpp for cpp, py, _ in slow]
    print(f"5 Hz, whole rectangle ({slow[0][2]} calls): C++ {statistics.median(c for c, _, _ in slow):.3f} s, "
          f"Python {statistics.median(p for _, p, _ in slow):.3f} s; extra wall time median "
          f"{100 * statistics.median(shares):+.2f} % (pairs: {', '.join(f'{100 * s:+.1f}' for s in shares)}; target <= 5 %)")
    fast = pairs(0.001, repetitions, 10.0)
    per_call = [(py - cpp) / calls * 1e6 for cpp, py, calls in fast]
    print(f"1 kHz, 10 s ({fast[0][2]} calls): C++ {statistics.median(c for c, _, _ in fast):.3f} s, "
          f"Python {statistics.median(p for _, p, _ in fast):.3f} s; per call median {statistics.median(per_call):.1f} us "
          f"(pairs: {', '.join(f'{u:.1f}' for u in per_call)})")


if __name__ == "__main__":
    main()
