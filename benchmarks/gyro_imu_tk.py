"""The free-hand gyro calibration (imu_tk's method) on imu_tk's own Xsens recording, beside imu_tk's results.

Prints the gyro's scale factors (imu_tk's K, in its frame and parameterisation, as counts per rad/s)
and the angles between the sensitive axes (frame-free), ours beside imu_tk's, the time, and what
moves the agreement: the accelerometer calibration the gravity directions come from, the
integration scheme, the bias model and the still detection. Issue 27's target: scale factors
within 0.1 %, angles within 5'. The recording: ../shared/peers/imu_tk (README.md there).
Run by hand: .venv/bin/python benchmarks/gyro_imu_tk.py
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from triadcal.estimator.gyro.free_hand import (
    IMU_TK_DEMO,
    FreeHandGyroResult,
    calibrate_free_hand,
    fit_gyro,
    gravity_directions,
)
from triadcal.estimator.model import DEG
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.triad_frame import inter_axis_angles_arcmin, parameter_set

IMU_TK = Path(__file__).resolve().parents[1] / ".." / "shared" / "peers" / "imu_tk"
START_KG = 6258 * DEG   # imu_tk's demo starts from K = 1/6258 (rad/s) per count
META = RunMeta(K_nominal_mV_per_g=(4096.0,) * 3, W0_nominal_mV=(32768.0,) * 3, g_mps2=9.81744, output_unit="counts")
PAIRS = ("xy", "xz", "yz")


def midpoint_exponential_steps(omega0: np.ndarray, omega1: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """The exact rotation for the mean rate of each step (another second-order scheme than RK4)."""
    omega = 0.5 * (omega0 + omega1)
    rate = np.maximum(np.linalg.norm(omega, axis=1), 1e-300)[:, None]
    half_angle = 0.5 * rate * dt[:, None]
    steps: np.ndarray = np.concatenate([np.cos(half_angle), np.sin(half_angle) * omega / rate], axis=1)
    return steps


def angles(result: FreeHandGyroResult) -> dict[str, float]:
    p = result.params
    return inter_axis_angles_arcmin(parameter_set(p.Kg, p.B, p.angles_arcmin))


def against_peer(result: FreeHandGyroResult, peer: dict[str, Any]) -> tuple[float, float]:
    """The largest |scale / imu_tk's - 1| (%) and |angle - imu_tk's| (arcmin)."""
    scale = float(np.abs(result.imu_tk.scale / np.array(peer["K_rad_s_per_count"]) - 1).max() * 100)
    ours, theirs = angles(result), peer["axis_angle_deviation_from_90deg_arcmin"]
    return scale, max(abs(ours[p] - theirs[p]) for p in PAIRS)


def main() -> None:
    acc, gyro = np.loadtxt(IMU_TK / "xsens_acc.txt"), np.loadtxt(IMU_TK / "xsens_gyro.txt")
    peer_all = json.loads((IMU_TK / "peer_results.json").read_text())
    peer = peer_all["gyro"]
    run, counts = RunData(acc[:, 0], None, acc[:, 1:], META), gyro[:, 1:]

    times = []
    for _ in range(3):
        start = time.perf_counter()
        base = calibrate_free_hand(run, counts, START_KG, detection=IMU_TK_DEMO, frame="imu_tk")
        times.append(time.perf_counter() - start)
    directions, init = base.directions, base.init_samples
    fit_times = []
    for _ in range(3):
        start = time.perf_counter()
        fit_gyro(run.t, counts, init, directions, base.dwells, DEG / START_KG)
        fit_times.append(time.perf_counter() - start)

    g = base.gyro
    print(f"{len(base.dwells)} dwells (threshold {base.threshold_multiplier:g}), {g.transitions} rotations; "
          f"cost {g.cost:.8f} (imu_tk {peer['final_cost']})")
    print("scale, counts per rad/s (1/K, imu_tk's frame)   ours        imu_tk      diff %     sigma %")
    for k, axis in enumerate("xyz"):
        ours, theirs = 1 / g.imu_tk.scale[k], 1 / peer["K_rad_s_per_count"][k]
        print(f"  {axis}  {ours:36.3f} {theirs:11.3f} {100 * (ours / theirs - 1):+10.5f} "
              f"{100 * g.sigma.Kg[k] / g.params.Kg[k]:10.4f}")
    print("90 deg - angle between axes, arcmin           ours        imu_tk      diff '")
    for pair in PAIRS:
        ours, theirs = angles(g)[pair], peer["axis_angle_deviation_from_90deg_arcmin"][pair]
        print(f"  {pair} {ours:36.3f} {theirs:11.3f} {ours - theirs:+10.4f}")
    print(f"time: calibrate_free_hand (accel scalar fit at the threshold + gyro fit) median {np.median(times):.2f} s, "
          f"gyro fit alone {np.median(fit_times):.2f} s (imu_tk calibrateAccGyro "
          f"{peer_all['timings_s']['calibrateAccGyro_in_process_median_of_5']} s, with its 9-threshold sweep)")

    print("\nwhat moves the agreement: largest |scale diff| %, largest |angle diff| ' against imu_tk")
    acc_tk = peer_all["acc"]
    tk_A = np.linalg.inv(np.array(acc_tk["T"]) * acc_tk["K_m_s2_per_count"])
    variants = {
        "as above (our accel fit, imu_tk frame, RK4, bias over 50 s)": g,
        "gravity from imu_tk's accel calibration": fit_gyro(
            run.t, counts, init, gravity_directions(tk_A, np.array(acc_tk["b_counts"]), run.outputs, base.dwells),
            base.dwells, DEG / START_KG),
        "integration: exact rotation of each step's mean rate": fit_gyro(
            run.t, counts, init, directions, base.dwells, DEG / START_KG, midpoint_exponential_steps),
        "bias over the first 30 s (imu_tk's library default)": fit_gyro(
            run.t, counts, int(np.searchsorted(run.t, run.t[0] + 30.0)) + 1, directions, base.dwells,
            DEG / START_KG),
    }
    for multiplier in (5.0, 7.0, None):
        detection = replace(IMU_TK_DEMO, threshold_multiplier=multiplier)
        found = calibrate_free_hand(run, counts, START_KG, detection=detection, frame="imu_tk")
        name = f"detection: threshold {multiplier:g}" if multiplier else \
            f"detection: scalar's sweep (chose {found.threshold_multiplier:g})"
        variants[f"{name}, {len(found.dwells)} dwells"] = found.gyro
    for name, result in variants.items():
        scale, angle = against_peer(result, peer)
        print(f"  {name:64s} {scale:9.5f} {angle:9.4f}")


if __name__ == "__main__":
    main()
