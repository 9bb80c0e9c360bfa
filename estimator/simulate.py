"""A virtual stand and triad that produce recordings with known truth.

The rig is driven by an injected random generator and evaluated at any given times,
so the same code makes a whole file at once (`simulate`) and feeds the simulated
devices chunk by chunk. Nothing here reads the wall clock.
"""
from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .model import (
    ARCMIN,
    ARCSEC,
    MISALIGNMENT_NAMES,
    LevelCheck,
    StandErrors,
    TriadParams,
    sensor_output,
    specific_force,
)
from .nominal import DEFAULT_NOMINAL, as_triple
from .results import CalibrationResult, parameter_set_from_model
from .runfile import BLOCK_ROWS, RunData, RunMeta, RunWriter
from .trajectory import STATIC_PLAN_KEY, HarmonicLaw, StaticPlan, Trajectory, peak_rate_and_acceleration
from .uncertainty import StandAccuracy

# Seed Table 3: sigmas of the errors drawn for a module.
TABLE3_SIGMA = {"W0_mg": 15.0, "K_percent": 1.0, "angle_deg": 1.0, "noise_mg": 15.0}


@dataclass(frozen=True)
class Imperfections:
    noise_mg: float = 15.0
    angle_noise_arcsec: float = 0.0
    angle_quantum_arcsec: float = 0.0
    # The two clocks (METHOD.md section 9): a row's angles were read offset_ms before the
    # module's clock stamp, and that clock runs clock_drift_ppm fast.
    angle_offset_ms: float = 0.0
    clock_drift_ppm: float = 0.0
    level_sigma_arcsec: float = 30.0
    # The zero offsets move with the module's temperature T: W0 + slope * (T - temp_start_C),
    # in output units per deg C; its sensor reads T with a little noise in 1/16 deg C steps (ADXL355).
    bias_thermal_slope_per_C: tuple[float, float, float] = (0.0, 0.0, 0.0)
    temp_noise_C: float = 0.01
    temp_quantum_C: float = 1.0 / 16.0

    @property
    def timing(self) -> tuple[float, float]:
        """(offset_ms, drift_ppm), the truth of a dynamic result's timing."""
        return self.angle_offset_ms, self.clock_drift_ppm

    def true_time_of_sample(self, t_s: npt.ArrayLike) -> np.ndarray:
        """When (true time) the module took the sample it stamped t_s."""
        t: np.ndarray = np.asarray(t_s) * (1.0 - self.clock_drift_ppm * 1e-6)
        return t

    def true_time_of_reading(self, t_s: npt.ArrayLike) -> np.ndarray:
        """When (true time) the stand read the angles a row stamped t_s holds."""
        t: np.ndarray = np.asarray(t_s) - self.angle_offset_ms * 1e-3
        return t


@dataclass(frozen=True)
class Truth:
    triad: TriadParams
    stand: StandErrors = StandErrors()
    delta_R_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def as_result(self, duration_s: float = 0.0, samples: int = 0,
                  timing: tuple[float, float] | None = None) -> CalibrationResult:
        """The truth as a result; `timing` (offset_ms, drift_ppm) for a run's two clocks."""
        return CalibrationResult("truth", parameter_set_from_model(self.triad, self.stand, self.delta_R_m,
                                                                   timing=timing),
                                 None, duration_s, samples)


@dataclass(frozen=True)
class SimulationConfig:
    truth: Truth
    trajectory: Trajectory
    sample_rate_hz: float = 1000.0
    R_nominal_m: tuple[float, float, float] = as_triple(r / 1e3 for r in DEFAULT_NOMINAL.R_mm)
    K_nominal: tuple[float, float, float] = DEFAULT_NOMINAL.K
    W0_nominal: tuple[float, float, float] = DEFAULT_NOMINAL.W0
    g: float = DEFAULT_NOMINAL.g_mps2
    imperfections: Imperfections = Imperfections()
    with_level_check: bool = True
    # What the virtual stand's spec sheet claims (the sidecar's stand_accuracy); None: it states none.
    stand_accuracy: StandAccuracy | None = None
    # The module starts at temp_start_C and warms at a steady rate; it reports its temperature
    # (the run's temp_C) when it warms or when asked.
    temp_start_C: float = 25.0
    warming_C_per_h: float = 0.0
    report_temperature: bool = False

    @property
    def reports_temperature(self) -> bool:
        return self.report_temperature or self.warming_C_per_h != 0.0

    def true_temperature_C(self, t_true_s: npt.ArrayLike) -> np.ndarray:
        """The module's temperature at true times."""
        temp: np.ndarray = self.temp_start_C + self.warming_C_per_h / 3600.0 * np.asarray(t_true_s, dtype=float)
        return temp

    @property
    def lever_arm_m(self) -> np.ndarray:
        arm: np.ndarray = np.asarray(self.R_nominal_m) + self.truth.delta_R_m
        return arm

    @property
    def samples(self) -> int:
        return int(round(self.trajectory.duration_s * self.sample_rate_hz))

    def sample_times(self) -> np.ndarray:
        return np.arange(self.samples) / self.sample_rate_hz


class VirtualRig:
    """The stand, its angle sensors and the triad, evaluated at requested times."""

    def __init__(self, config: SimulationConfig, rng: np.random.Generator | None,
                 temperature_rng: np.random.Generator | None = None) -> None:
        self.config = config
        self.rng = rng
        self.temperature_rng = rng if temperature_rng is None else temperature_rng

    def angle_readings(self, t: npt.ArrayLike) -> np.ndarray:
        """What the angle sensors report in the rows stamped t (rad, (n, 2)): read offset_ms
        earlier, offset by dlambda, noisy, quantised."""
        c, imp = self.config, self.config.imperfections
        readings = c.trajectory.evaluate(imp.true_time_of_reading(t)).angle.copy()
        # The servo follows the readings, so the law is in readings and true = reading + dlambda.
        if imp.angle_noise_arcsec > 0:
            assert self.rng is not None  # only specific_force() goes without one
            readings += self.rng.normal(0.0, imp.angle_noise_arcsec * ARCSEC, readings.shape)
        if imp.angle_quantum_arcsec > 0:
            q = imp.angle_quantum_arcsec * ARCSEC
            readings = np.round(readings / q) * q
        return readings

    def specific_force(self, t: npt.ArrayLike) -> np.ndarray:
        """At the samples the module stamped t (taken at its clock's true time)."""
        c = self.config
        motion = c.trajectory.evaluate(c.imperfections.true_time_of_sample(t))
        s = c.truth.stand
        l1 = motion.angle[:, 0] + s.dlambda1
        l2 = motion.angle[:, 1] + s.dlambda2
        return specific_force(l1, l2, motion.rate[:, 0], motion.rate[:, 1], motion.acc[:, 0], motion.acc[:, 1],
                              c.lever_arm_m, s.dpsi, s.dtheta, c.g)

    def outputs(self, t: npt.ArrayLike) -> np.ndarray:
        """The triad's outputs in mV, (n, 3), their zero offsets moved by the module's temperature."""
        c = self.config
        f = self.specific_force(t)
        noise_g = c.imperfections.noise_mg * 1e-3
        assert self.rng is not None  # only specific_force() goes without one
        noise = self.rng.normal(0.0, 1.0, f.shape) * noise_g * c.truth.triad.K
        output = sensor_output(f, c.truth.triad, noise)
        slope = np.asarray(c.imperfections.bias_thermal_slope_per_C, dtype=float)
        if slope.any():
            warming = c.true_temperature_C(c.imperfections.true_time_of_sample(t)) - c.temp_start_C
            output = output + warming[:, None] * slope
        return output

    def temperature_readings(self, t: npt.ArrayLike) -> np.ndarray:
        """What the module's temperature sensor reports in the samples stamped t (deg C, (n,))."""
        c, imp = self.config, self.config.imperfections
        temp = c.true_temperature_C(imp.true_time_of_sample(t))
        if imp.temp_noise_C > 0:
            assert self.temperature_rng is not None
            temp = temp + self.temperature_rng.normal(0.0, imp.temp_noise_C, temp.shape)
        if imp.temp_quantum_C > 0:
            temp = np.round(temp / imp.temp_quantum_C) * imp.temp_quantum_C
        return temp

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Readings and outputs at times t: what one acquisition chunk holds."""
        return self.angle_readings(t), self.outputs(t)

    def level_reading(self) -> LevelCheck:
        """The extra step: dpsi - dlambda2 as a level or quadrant reads it."""
        imp = self.config.imperfections
        truth = self.config.truth.stand.level_check
        assert self.rng is not None  # only specific_force() goes without one
        measured = truth + self.rng.normal(0.0, imp.level_sigma_arcsec * ARCSEC)
        return LevelCheck(measured / ARCMIN, imp.level_sigma_arcsec / 60.0)

    def meta(self, level: LevelCheck | None, extra: dict[str, Any] | None = None) -> RunMeta:
        c = self.config
        extra = dict(extra or {})
        if c.stand_accuracy is not None:
            extra["stand_accuracy"] = c.stand_accuracy.to_json()
        return RunMeta(R_nominal_mm=tuple(1e3 * x for x in c.R_nominal_m), K_nominal_mV_per_g=tuple(c.K_nominal),
                       W0_nominal_mV=tuple(c.W0_nominal), g_mps2=c.g, level_check=level, extra=extra)


@dataclass(frozen=True)
class SimulatedRun:
    run: RunData
    truth: CalibrationResult
    config: SimulationConfig


def _rig_and_meta(config: SimulationConfig, rng: np.random.Generator) -> tuple[VirtualRig, RunMeta]:
    """The rig, and the run's sidecar (the level reading drawn first, before any sample). A module
    that reports its temperature draws that sensor's noise from a generator of its own, seeded
    from rng next, so the file written block by block holds the same readings as simulate's."""
    rig = VirtualRig(config, rng)
    level = rig.level_reading() if config.with_level_check else None
    if config.reports_temperature:
        rig.temperature_rng = np.random.default_rng(int(rng.integers(2**63)))
    peak_rate, peak_acc = peak_rate_and_acceleration(config.trajectory)
    simulated: dict[str, Any] = {"peak_rate_deg_s": float(np.degrees(peak_rate)),
                                 "peak_acceleration_deg_s2": float(np.degrees(peak_acc)),
                                 "noise_mg": config.imperfections.noise_mg,
                                 "sample_rate_hz": config.sample_rate_hz}
    if config.reports_temperature:
        simulated.update(temp_start_C=config.temp_start_C, warming_C_per_h=config.warming_C_per_h,
                         bias_thermal_slope_per_C=list(config.imperfections.bias_thermal_slope_per_C))
    extra: dict[str, Any] = {"simulated": simulated}
    if isinstance(config.trajectory, StaticPlan):
        extra[STATIC_PLAN_KEY] = config.trajectory.sidecar_entry()
    return rig, rig.meta(level, extra)


def simulate(config: SimulationConfig, rng: np.random.Generator) -> SimulatedRun:
    rig, meta = _rig_and_meta(config, rng)
    t = config.sample_times()
    readings, outputs = rig.sample(t)
    temp = rig.temperature_readings(t) if config.reports_temperature else None
    run = RunData(t, readings, outputs, meta, temp)
    return SimulatedRun(run, config.truth.as_result(run.duration_s, run.samples, config.imperfections.timing),
                        config)


@dataclass(frozen=True)
class SimulatedFile:
    """What simulate_to_file wrote: the run's sidecar, its truth and its extent."""

    meta: RunMeta
    truth: CalibrationResult
    samples: int
    duration_s: float


def simulate_to_file(config: SimulationConfig, rng: np.random.Generator, csv_path: str | Path,
                     block_samples: int = BLOCK_ROWS) -> SimulatedFile:
    """simulate's run written block by block (the CSV and its sidecar, atomically), never in memory
    whole: the same samples to the bit, and rng left where simulate leaves it. simulate draws all
    the angle readings' noise before all the outputs', so the readings draw from a copy of rng
    and rng itself skips their draws first."""
    rig, meta = _rig_and_meta(config, rng)
    readings_rig = VirtualRig(config, copy.deepcopy(rng))
    reports_temperature = config.reports_temperature
    n = config.samples
    starts = range(0, n, block_samples)
    if config.imperfections.angle_noise_arcsec > 0:
        for start in starts:
            rng.standard_normal((min(block_samples, n - start), 2))
    with RunWriter(csv_path, meta, with_angles=True, with_temperature=reports_temperature) as writer:
        for start in starts:
            t = np.arange(start, min(n, start + block_samples)) / config.sample_rate_hz
            temp = rig.temperature_readings(t) if reports_temperature else None
            writer.write(t, readings_rig.angle_readings(t), rig.outputs(t), temp)
    duration_s = (n - 1) / config.sample_rate_hz if n > 1 else 0.0
    return SimulatedFile(meta, config.truth.as_result(duration_s, n, config.imperfections.timing), n, duration_s)


def drawn_stand(rng: np.random.Generator, levelling_arcmin: float, zero_arcmin: float) -> StandErrors:
    """A stand whose levelling (dpsi, dtheta) and angle-sensor zeros (dlambda1, dlambda2) are draws
    of N(0, levelling_arcmin) and N(0, zero_arcmin): what a sidecar stating those sigmas promises."""
    dpsi, dtheta = rng.normal(0.0, levelling_arcmin, 2) * ARCMIN
    dlambda1, dlambda2 = rng.normal(0.0, zero_arcmin, 2) * ARCMIN
    return StandErrors(dpsi=float(dpsi), dtheta=float(dtheta), dlambda1=float(dlambda1), dlambda2=float(dlambda2))


def random_triad(rng: np.random.Generator, K_nominal: Sequence[float] = DEFAULT_NOMINAL.K,
                 W0_nominal: Sequence[float] = DEFAULT_NOMINAL.W0,
                 sigma: Mapping[str, float] = TABLE3_SIGMA) -> TriadParams:
    K = np.asarray(K_nominal, float) * (1 + rng.normal(0, sigma["K_percent"] / 100, 3))
    W0 = np.asarray(W0_nominal, float) + rng.normal(0, sigma["W0_mg"] / 1000, 3) * np.asarray(K_nominal, float)
    angles = dict(zip(MISALIGNMENT_NAMES, rng.normal(0, np.radians(sigma["angle_deg"]), 6)))
    return TriadParams(K=K, W0=W0).with_misalignment(angles)


def triad_from_deviations(dW0_mg: npt.ArrayLike, dK_percent: npt.ArrayLike, angles_arcmin: Mapping[str, float],
                          K_nominal: Sequence[float] = DEFAULT_NOMINAL.K,
                          W0_nominal: Sequence[float] = DEFAULT_NOMINAL.W0) -> TriadParams:
    K_nom = np.asarray(K_nominal, float)
    return TriadParams(K=K_nom * (1 + np.asarray(dK_percent) / 100),
                       W0=np.asarray(W0_nominal, float) + np.asarray(dW0_mg) / 1000 * K_nom,
                       ).with_misalignment({k: v * ARCMIN for k, v in angles_arcmin.items()})


# Seed Table 4's module (both experiments use it).
TABLE4_TRIAD: dict[str, Any] = dict(dW0_mg=(10.0, 6.8, -6.0), dK_percent=(0.5, 1.0, -1.5),
                    angles_arcmin={"alpha_x": -18, "alpha_y": 30, "beta_x": -24, "beta_z": -12,
                                   "gamma_y": 18, "gamma_z": -30})


def _table4(dpsi: float, dtheta: float, dR_mm: tuple[float, float, float],
            sensor_offsets_arcmin: tuple[float, float] = (0.0, 0.0)) -> SimulationConfig:
    dlambda1, dlambda2 = (a * ARCMIN for a in sensor_offsets_arcmin)
    truth = Truth(triad_from_deviations(**TABLE4_TRIAD),
                  StandErrors(dpsi=dpsi * ARCMIN, dtheta=dtheta * ARCMIN, dlambda1=dlambda1, dlambda2=dlambda2),
                  np.asarray(dR_mm, float) / 1e3)
    return SimulationConfig(truth, HarmonicLaw())


def _table5_like() -> SimulationConfig:
    triad = TriadParams(K=np.array([171.5, 175.8, 174.7]), W0=np.array([1504.2, 1500.2, 1495.5])).with_misalignment(
        {"alpha_y": -30 * ARCMIN, "beta_z": 30 * ARCMIN, "alpha_x": 15 * ARCMIN, "gamma_z": 72 * ARCMIN,
         "beta_x": 10 * ARCMIN, "gamma_y": 143 * ARCMIN})
    # The chips sit at (-dx2, -dy2, -dz2) = (7, -15, 4) mm from the module's centre (seed ch. 4).
    truth = Truth(triad, StandErrors(dpsi=-30 * ARCMIN, dtheta=40 * ARCMIN), np.array([-7.0, 15.0, -4.0]) / 1e3)
    return SimulationConfig(truth, HarmonicLaw())


def _static_12(rng: np.random.Generator) -> SimulationConfig:
    return SimulationConfig(Truth(random_triad(rng)), StaticPlan.standard(12, dwell_s=60.0), sample_rate_hz=100.0)


def _random_dynamic(rng: np.random.Generator) -> SimulationConfig:
    stand = StandErrors(dpsi=rng.normal(0, 30) * ARCMIN, dtheta=rng.normal(0, 30) * ARCMIN)
    return SimulationConfig(Truth(random_triad(rng), stand, rng.normal(0, 10, 3) / 1e3), HarmonicLaw())


PRESETS = {
    "table4-exp1": lambda rng: _table4(30.0, -20.0, (15.0, 9.0, 5.0)),
    "table4-exp2": lambda rng: _table4(-60.0, 30.0, (10.0, 5.0, -6.0)),
    # Experiment 1 with angle sensors whose zeros are off by 4' and 6': the stand a static run
    # cannot see past, which the dynamic run's levelling corrects (issue 12).
    "table4-exp1-offsets": lambda rng: _table4(30.0, -20.0, (15.0, 9.0, 5.0), sensor_offsets_arcmin=(4.0, 6.0)),
    "static-12": _static_12,
    "table5-like": lambda rng: _table5_like(),
    "random-dynamic": _random_dynamic,
}


def preset(name: str, rng: np.random.Generator) -> SimulationConfig:
    """A named scenario; presets with random truth draw it from rng."""
    if name not in PRESETS:
        raise KeyError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
    return PRESETS[name](rng)


def with_overrides(config: SimulationConfig, **changes: Any) -> SimulationConfig:
    """A copy with imperfection or top-level fields changed by name."""
    imperfection_fields = set(Imperfections.__dataclass_fields__)
    imp = {k: v for k, v in changes.items() if k in imperfection_fields}
    top = {k: v for k, v in changes.items() if k not in imperfection_fields}
    if imp:
        top["imperfections"] = replace(config.imperfections, **imp)
    return replace(config, **top)
