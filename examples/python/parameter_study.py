"""ctc's position gain kp against its tracking error on the rectangle, one 10 s run per value.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/parameter_study.py
"""
import armsim

print(f"{'kp':>6} {'mse after reach (mm^2)':>24} {'transition time (s)':>20}")
for kp in (4, 8, 12, 24, 48):
    s = armsim.run(armsim.load_scene("rectangle", **{"controllers.ctc.kp": kp}), "ctc", duration=10).summary
    mse, reach = s["mse_after_reach_mm2"], s["transition_time_s"]
    print(f"{kp:>6} {'-' if mse is None else f'{mse:.4g}':>24} {'not reached' if reach is None else f'{reach:.2f}':>20}")
