"""The scalar method on two real free-hand recordings, with the defaults and with tuned options.

For each recording and setting: chi2/dof, dwells kept and dropped, the angles between the
sensitive axes minus the peer tool's, and the axis sensitivities against the peer's (%).
The recordings live in ../shared/peers (imu_tk's Xsens recording and OpenAXES' imu9 ADXL355
one; README.md in each folder). Run by hand: .venv/bin/python benchmarks/scalar_defaults.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
from triadcal.estimator.results import CalibrationResult  # noqa: E402
from triadcal.estimator.runfile import RunData, RunMeta  # noqa: E402
from triadcal.estimator.scalar import calibrate_scalar  # noqa: E402
from triadcal.estimator.triad_frame import axis_sensitivities, inter_axis_angles_arcmin  # noqa: E402

PEERS = ROOT / ".." / "shared" / "peers"
IMU_TK = PEERS / "imu_tk"
OPENAXES = PEERS / "openaxes"
OPENAXES_LOG = OPENAXES / "log_imu9_2022-06-22_22-13-55.csv"
G = 9.81744  # imu_tk's demo
# imu_tk's demo detection (50 s initial still period; intervals of 100 samples and more, untrimmed)
IMU_TK_TUNED = dict(init_still_s=50.0, window_samples=101, min_dwell_s=1.0, trim_s=0.0)
# imu_tk's detection for hand-held still periods of 0.5 to 2 s: untrimmed, from 0.5 s
OPENAXES_TUNED = dict(init_still_s=30.0, window_samples=101, min_dwell_s=0.5, trim_s=0.0)
PAIRS = ("xy", "xz", "yz")


def peer_axes(A: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """Sensitivities (rows' norms) and 90 deg minus the angle of each pair of rows, arcmin."""
    n = A / np.linalg.norm(A, axis=1)[:, None]
    angles = {p: 5400.0 - float(np.degrees(np.arccos(n["xyz".index(p[0])] @ n["xyz".index(p[1])]))) * 60
              for p in PAIRS}
    return np.linalg.norm(A, axis=1), angles


def imu_tk_recording() -> tuple[RunData, np.ndarray, dict[str, float]]:
    peer = json.loads((IMU_TK / "peer_results.json").read_text())
    data = np.loadtxt(IMU_TK / "xsens_acc.txt")
    meta = RunMeta(R_nominal_mm=(0.0, 0.0, 0.0), K_nominal_mV_per_g=(4096.0,) * 3, W0_nominal_mV=(32768.0,) * 3,
                   g_mps2=G, output_unit="counts")
    acc = peer["acc"]
    sens, angles = peer_axes(G * np.linalg.inv(np.array(acc["T"]) @ np.diag(acc["K_m_s2_per_count"])))
    return RunData(data[:, 0], None, data[:, 1:4], meta), sens, angles


def openaxes_recording() -> tuple[RunData, np.ndarray, dict[str, float]]:
    """The ADXL355's m/s^2 as the outputs (nominal scale g per g, zero 0)."""
    peer = json.loads((OPENAXES / "peer_results.json").read_text())["adxl355_acc"]
    data = np.genfromtxt(OPENAXES_LOG, delimiter=";", skip_header=1, usecols=(2, 8, 9, 10))
    meta = RunMeta(R_nominal_mm=(0.0, 0.0, 0.0), K_nominal_mV_per_g=(G,) * 3, W0_nominal_mV=(0.0,) * 3,
                   g_mps2=G, output_unit="counts")
    sens, angles = peer_axes(G * np.linalg.inv(np.reshape(peer["TK_column_major"], (3, 3), order="F")))
    return RunData((data[:, 0] - data[0, 0]) * 1e-6, None, data[:, 1:4], meta), sens, angles


def figures(result: CalibrationResult, sens: np.ndarray, angles: dict[str, float]) -> dict[str, Any]:
    ours = inter_axis_angles_arcmin(result.values)
    sigma = result.flat_sigma()
    return {"chi2_per_dof": result.extra["chi2_per_dof"], "dwells": len(result.extra["dwells"]),
            "dropped": len(result.extra.get("dropped_dwells", [])),
            "angles_minus_peer_arcmin": {p: ours[p] - angles[p] for p in PAIRS},
            "scales_minus_peer_pct": list(100 * (axis_sensitivities(result.values) / sens - 1)),
            "angle_sigma_arcmin": [sigma[n] for n in ("alpha_x", "beta_x", "gamma_y")]}


def row(name: str, settings: str, f: dict[str, Any]) -> str:
    angles = ", ".join(f"{v:+.2f}" for v in f["angles_minus_peer_arcmin"].values())
    scales = ", ".join(f"{v:+.3f}" for v in f["scales_minus_peer_pct"])
    return (f"| {name} | {settings} | {f['chi2_per_dof']:.2f} | {f['dwells']} / {f['dropped']} | {angles} "
            f"| {scales} |")


def main() -> int:
    missing = [p for p in (IMU_TK / "xsens_acc.txt", OPENAXES_LOG) if not p.exists()]
    if missing:
        print(f"peer data not found: {', '.join(str(p.resolve()) for p in missing)}", file=sys.stderr)
        return 1
    print("| recording | settings | chi2/dof | dwells kept / dropped | angles xy, xz, yz minus peer (') "
          "| scales x, y, z minus peer (%) |")
    print("|---|---|---|---|---|---|")
    for name, load, tuned in (("imu_tk Xsens", imu_tk_recording, IMU_TK_TUNED),
                              ("OpenAXES imu9 ADXL355", openaxes_recording, OPENAXES_TUNED)):
        run, sens, angles = load()
        for settings, options in (("defaults", {}), ("tuned", tuned)):
            label = settings if not options else ", ".join(f"{k}={v:g}" for k, v in options.items())
            print(row(name, label, figures(calibrate_scalar(run, **options), sens, angles)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
