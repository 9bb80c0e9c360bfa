"""The session's settings (what the wizard's steps chose) and its results (Qt-free): what the
engine runs a calibration by and what it keeps of it."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from triadcal.estimator.dynamic import EstimateTrack
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.nominal import DEFAULT_NOMINAL, Nominal
from triadcal.estimator.requirements import StandRequirements, stand_requirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, peak_rate_and_acceleration
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K, StandAccuracy

from .multi_module import CalibratedSession
from .profile import Profile
from .verdict_reasons import ReasonContext


@dataclass
class SessionSettings:
    """Page 1 of the wizard, and what the later pages add."""

    operator: str = ""
    serial: str = ""
    K_nominal: tuple[float, float, float] = DEFAULT_NOMINAL.K
    W0_nominal: tuple[float, float, float] = DEFAULT_NOMINAL.W0
    R_nominal_mm: tuple[float, float, float] = DEFAULT_NOMINAL.R_mm
    accuracy_class_mg: float = 10.0
    range_g: float = 2.0
    coverage_k: float = DEFAULT_COVERAGE_K  # U = k u in every verdict and in the planner (METHOD.md section 10)
    known_dR_mm: tuple[float, float, float] | None = None  # the fixture's known chip offset, if given
    levelled_within_arcmin: float | None = None  # the base's levelling step 3 confirmed, None until ticked
    level_check: LevelCheck | None = None
    static_plan: StaticPlan | None = None
    dynamic_law: HarmonicLaw | None = None
    dynamic_plan_name: str = "seed's law"  # or "shortest plan for this accuracy"
    static_first: bool = True  # the run order when both procedures run (the engineer's choice)
    fixture_path: Path | None = None  # several modules on the platter (triadcal-fixture/1): a session
    angle_sensor_sigma_arcmin: float | None = None  # the stand's spec sheet (the profile's); None: Table 2's
    angle_zero_sigma_arcmin: float | None = None  # its sensors' zeros (the profile's); None: the readings' sigma

    @classmethod
    def from_profile(cls, profile: Profile) -> SessionSettings:
        s = profile.session
        return cls(K_nominal=tuple(s.get("K_nominal_mV_per_g", DEFAULT_NOMINAL.K)),
                   W0_nominal=tuple(s.get("W0_nominal_mV", DEFAULT_NOMINAL.W0)),
                   R_nominal_mm=tuple(s.get("R_nominal_mm", DEFAULT_NOMINAL.R_mm)),
                   accuracy_class_mg=float(s.get("accuracy_class_mg", 10.0)), range_g=float(s.get("range_g", 2.0)),
                   coverage_k=float(s.get("coverage_k", DEFAULT_COVERAGE_K)),
                   angle_sensor_sigma_arcmin=s.get("angle_sensor_sigma_arcmin"),
                   angle_zero_sigma_arcmin=s.get("angle_zero_sigma_arcmin"))

    def methods(self) -> tuple[str, ...]:
        """The procedures with a plan, in the order they run (static first unless chosen otherwise)."""
        order = (("static", self.static_plan), ("dynamic", self.dynamic_law))
        return tuple(m for m, plan in (order if self.static_first else order[::-1]) if plan is not None)

    @property
    def nominal(self) -> Nominal:
        return Nominal(self.K_nominal, self.W0_nominal)

    def meta(self) -> RunMeta:
        extra: dict = {"session": {"operator": self.operator, "serial": self.serial,
                                   "accuracy_class_mg": self.accuracy_class_mg, "range_g": self.range_g,
                                   "coverage_k": self.coverage_k}}
        accuracy = self.stand_accuracy()
        if accuracy is not None:
            extra["stand_accuracy"] = accuracy.to_json()
        return RunMeta(R_nominal_mm=self.R_nominal_mm, K_nominal_mV_per_g=self.K_nominal,
                       W0_nominal_mV=self.W0_nominal, level_check=self.level_check, extra=extra)

    def stand_accuracy(self) -> StandAccuracy | None:
        """What the static budget takes for the stand (METHOD.md section 10): the levelling step 3
        confirmed and the angle sensors' spec from the profile; None when neither is known (Table 2's)."""
        if self.levelled_within_arcmin is None and self.angle_sensor_sigma_arcmin is None:
            return None
        table2 = StandAccuracy()
        return StandAccuracy(table2.levelling_sigma_arcmin if self.levelled_within_arcmin is None
                             else self.levelled_within_arcmin,
                             table2.angle_sensor_sigma_arcmin if self.angle_sensor_sigma_arcmin is None
                             else float(self.angle_sensor_sigma_arcmin), stated=True,
                             angle_zero_sigma_arcmin=self.angle_zero_sigma_arcmin)

    def reason_context(self, results: dict[str, CalibrationResult]) -> ReasonContext:
        """What explains a failed verdict of these results: the steps' readings and the plans run."""
        stand = results["dynamic"].values.stand if "dynamic" in results else None
        levelling = None if not stand else (stand["delta_psi_arcmin"], stand["delta_theta_c_arcmin"])
        return ReasonContext(self.level_check, self.levelled_within_arcmin,
                             self.dynamic_law.oscillation_s if self.dynamic_law else None,
                             self.static_plan.dwell_s if self.static_plan else None, levelling)

    def requirement(self) -> StandRequirements:
        """Seed eqs. 6-8 for this class and range, at the peak rate of the chosen dynamic law
        (the seed's 75 deg/s until one is chosen): dR's requirement depends on it (eq. 8)."""
        rate = 75.0 if self.dynamic_law is None else peak_rate_deg_s(self.dynamic_law)
        return stand_requirements(self.accuracy_class_mg, self.range_g, rate)


@lru_cache(maxsize=32)
def peak_rate_deg_s(law: HarmonicLaw) -> float:
    """The law's peak rate, once per law: it samples the whole law (26 ms for a 600 s one), and the
    window asks for the requirement at every redraw of its estimates."""
    return math.degrees(peak_rate_and_acceleration(law)[0])


@dataclass
class SessionResults:
    runs: dict[str, RunData] = field(default_factory=dict)        # "static", "dynamic"
    recordings: dict[str, Path] = field(default_factory=dict)     # the crash-safe recording of each run
    results: dict[str, CalibrationResult] = field(default_factory=dict)
    tracks: dict[str, EstimateTrack] = field(default_factory=dict)  # the dynamic filter's, per step
    modules: CalibratedSession | None = None   # a multi-module session's results, instead of the above

    def for_view(self) -> SessionResults:
        """What the window shows of them: the runs' samples and the tracks stay with the engine, which
        saves them (the window has had the streams and the estimates live)."""
        return replace(self, runs={}, tracks={})


def safe_file_name(name: str) -> str:
    """A serial number as a file-name part."""
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name.strip())
