"""A joint-space PD controller written in Python, beside the built-in ctc and pid on the circle.

Run it from the repository root, after building (cmake --build build):

    PYTHONPATH=build/python /usr/bin/python3 examples/python/pd_circle.py out.png

It prints the comparison table `armsim compare` prints and plots each controller's end-effector
error against time to out.png (default: pd_circle.png in the working directory). The circle adds
an 8 kg payload at 25 s: the PD, with no integral action, then holds a steady error.
"""
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt
import numpy as np

import armsim


class JointPd(armsim.Controller):
    """tau = c + g + diag(M) (kp e + kd de/dt) on the joint reference, as motor voltages."""
    name = "py-pd"
    sample_time = 0.002  # s: a multiple of the scene's 1 ms physics step

    def __init__(self, kp=400.0, kd=40.0):
        self.kp, self.kd = kp, kd

    def reset(self, setup):
        self.setup, self.model = setup, setup.model

    def compute(self, t, q, qdot):
        q_r, qdot_r, _ = self.setup.joint_reference(t)
        m = np.diag(self.model.mass_matrix(q))
        tau = self.model.bias_forces(q, qdot) + m * (self.kp * (q_r - q) + self.kd * (qdot_r - qdot))
        limit = self.setup.voltage_limit
        return np.clip(self.model.voltages(tau, qdot), -limit, limit)


def main(png="pd_circle.png"):
    scene = armsim.load_scene("circle")
    results = armsim.compare(scene, [JointPd(), "ctc", "pid"], duration=30)
    print(armsim.comparison_table(scene, list(results.values())))

    fig, ax = plt.subplots(figsize=(8, 4))
    for name, result in results.items():
        ax.semilogy(result.series["t"], 1e3 * result.series["dp"], label=name)
    ax.axvline(25, color="grey", linestyle=":", label="8 kg payload")
    ax.set(xlabel="time t (s)", ylabel="end-effector error dp (mm)", title=f"{scene.name}: {scene.description}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1))  # outside the data
    fig.savefig(png, dpi=120, bbox_inches="tight")
    print(f"wrote {png}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
