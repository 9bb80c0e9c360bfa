"""Monte-Carlo studies of the seed's claims 2 and 3 on the virtual stand (docs/studies.md).

`levelling`: both methods on stands misleveled by L about each axis (dpsi and dtheta each
+-L, signs drawn per seed), L = 0..60': the static method's error grows with L, the
dynamic method's does not (claim 2: invariance to levelling). `duration`: both methods on
a stand levelled within Table 2's spec (+-2' about each axis) for runs of increasing
length: the error reached against the test's duration (claim 3: speed). `zeros`: both
methods on a stand levelled within spec whose angle sensors' zeros are off by Z (dlambda1
and dlambda2 each +-Z, signs drawn per seed), its sidecar stating Z as the zeros' sigma:
the static method's error grows with Z and its u must follow it (METHOD.md section 10);
the dynamic method estimates dtheta_c and dlambda2 and does not notice.

Each seed draws a module from Table 3 and a lever-arm error dR ~ N(0, 10 mm); the same
seed index gives the same module at every point, so the curves differ by the point's
setting and the noise only. Both methods sample at the same rate with the same noise (the
same sensor); the stand states levelling 2' and exact angle readings (its sidecar's
`stand_accuracy`), as the simulated angle sensors are, and its zeros' offset as their sigma
(0 outside the zeros study). A point's figures are the RMS over
seeds and over the group's parameters of the error against the truth and of the stated u,
and the share of parameters whose truth lies within U = k u.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np

from .atomic import atomic_open
from .deviation import deviation, deviation_sigma
from .errors import InputError
from .methods import METHODS
from .model import ARCMIN, AXES, MISALIGNMENT_NAMES, StandErrors
from .nominal import Nominal
from .results import CalibrationResult
from .simulate import SimulationConfig, Truth, random_triad, simulate
from .trajectory import HarmonicLaw, StaticPlan
from .uncertainty import DEFAULT_COVERAGE_K, StandAccuracy

Method = Literal["static", "dynamic"]
STUDIED: tuple[Method, ...] = ("static", "dynamic")   # each one's index seeds its runs
# Parameter groups, each in its deviation unit.
GROUPS: dict[str, tuple[str, tuple[str, ...]]] = {
    "W0": ("mg", tuple(f"W0_{a}" for a in AXES)),
    "dK": ("%", tuple(f"K_{a}" for a in AXES)),
    "angles": ("arcmin", MISALIGNMENT_NAMES),
}
STATIC_POSITIONS = 12
TABLE2_LEVELLING_ARCMIN = 2.0
STATED_ACCURACY = StandAccuracy(TABLE2_LEVELLING_ARCMIN, 0.0, stated=True)


class StudyInputError(InputError):
    """Study settings that cannot be run; the message names the setting."""


@dataclass(frozen=True)
class StudyPoint:
    """One setting of one method: the stand's levelling error (arcmin about each axis), the
    run's length (dynamic: seconds of oscillation after 10 s still; static: dwell per position)
    and the angle sensors' zero offset (arcmin on each axis, stated as their sigma)."""

    method: Method
    levelling_arcmin: float
    length_s: float
    zero_arcmin: float = 0.0

    def trajectory(self) -> HarmonicLaw | StaticPlan:
        if self.method == "dynamic":
            return HarmonicLaw(oscillation_s=self.length_s, ramp_s=min(15.0, self.length_s / 2))
        return StaticPlan.standard(STATIC_POSITIONS, dwell_s=self.length_s)

    @property
    def duration_s(self) -> float:
        return self.trajectory().duration_s


@dataclass(frozen=True)
class StudySettings:
    seeds: int = 20
    sample_rate_hz: float = 1000.0
    noise_mg: float = 15.0
    base_seed: int = 0
    coverage_k: float = DEFAULT_COVERAGE_K

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise StudyInputError(f"seeds must be at least 1, got {self.seeds}")
        if not (math.isfinite(self.sample_rate_hz) and self.sample_rate_hz > 0):
            raise StudyInputError(f"the sample rate must be positive, got {self.sample_rate_hz:g} Hz")
        if not (math.isfinite(self.noise_mg) and self.noise_mg > 0):
            raise StudyInputError(f"the output noise must be positive, got {self.noise_mg:g} mg")


@dataclass(frozen=True)
class GroupFigures:
    """A group's RMS error against the truth and RMS stated u, in its deviation unit."""

    rms_error: float
    rms_u: float


@dataclass(frozen=True)
class StudyRow:
    """One point's figures over its seeds."""

    point: StudyPoint
    seeds: int
    groups: dict[str, GroupFigures]
    within_U: float   # share of parameters (all groups, all seeds) whose truth lies within k u


@dataclass
class _Sums:
    squared_error: dict[str, float] = field(default_factory=lambda: dict.fromkeys(GROUPS, 0.0))
    squared_u: dict[str, float] = field(default_factory=lambda: dict.fromkeys(GROUPS, 0.0))
    count: dict[str, int] = field(default_factory=lambda: dict.fromkeys(GROUPS, 0))
    inside: int = 0
    seeds: int = 0

    def add(self, other: _Sums) -> None:
        for g in GROUPS:
            self.squared_error[g] += other.squared_error[g]
            self.squared_u[g] += other.squared_u[g]
            self.count[g] += other.count[g]
        self.inside += other.inside
        self.seeds += other.seeds

    def row(self, point: StudyPoint) -> StudyRow:
        groups = {g: GroupFigures(math.sqrt(self.squared_error[g] / self.count[g]),
                                  math.sqrt(self.squared_u[g] / self.count[g])) for g in GROUPS if self.count[g]}
        return StudyRow(point, self.seeds, groups, self.inside / max(1, sum(self.count.values())))


def levelling_points(levelling_arcmin: Sequence[float] = (0.0, 15.0, 30.0, 45.0, 60.0),
                     oscillation_s: float = 90.0, dwell_s: float = 30.0) -> list[StudyPoint]:
    """Both methods at each levelling error: the seed's 90 s of oscillation, 12 positions of dwell_s."""
    if any(not (math.isfinite(x) and x >= 0) for x in levelling_arcmin):
        raise StudyInputError(f"levelling errors must be zero or positive arcmin, got {list(levelling_arcmin)}")
    return [p for x in levelling_arcmin for p in (StudyPoint("static", x, _length(dwell_s, "dwell")),
                                                  StudyPoint("dynamic", x, _length(oscillation_s, "oscillation")))]


def duration_points(oscillation_s: Sequence[float] = (30.0, 60.0, 90.0),
                    dwell_s: Sequence[float] = (5.0, 20.0, 60.0, 180.0),
                    levelling_arcmin: float = TABLE2_LEVELLING_ARCMIN) -> list[StudyPoint]:
    """Dynamic runs of each oscillation time and static runs of each dwell, on a stand within spec."""
    return ([StudyPoint("dynamic", levelling_arcmin, _length(s, "oscillation")) for s in oscillation_s]
            + [StudyPoint("static", levelling_arcmin, _length(s, "dwell")) for s in dwell_s])


def zeros_points(zero_arcmin: Sequence[float] = (0.0, 5.0, 10.0, 20.0), oscillation_s: float = 90.0,
                 dwell_s: float = 30.0) -> list[StudyPoint]:
    """Both methods at each zero offset, on a stand within Table 2's levelling spec."""
    if any(not (math.isfinite(x) and x >= 0) for x in zero_arcmin):
        raise StudyInputError(f"zero offsets must be zero or positive arcmin, got {list(zero_arcmin)}")
    return [p for z in zero_arcmin
            for p in (StudyPoint("static", TABLE2_LEVELLING_ARCMIN, _length(dwell_s, "dwell"), float(z)),
                      StudyPoint("dynamic", TABLE2_LEVELLING_ARCMIN, _length(oscillation_s, "oscillation"), float(z)))]


def _length(seconds: float, what: str) -> float:
    if not (math.isfinite(seconds) and seconds > 0):
        raise StudyInputError(f"the {what} time must be positive, got {seconds:g} s")
    return float(seconds)


def _truth(settings: StudySettings, seed: int, point: StudyPoint) -> Truth:
    rng = np.random.default_rng((settings.base_seed, seed, 0))
    triad = random_triad(rng)
    dR_m = rng.normal(0.0, 10.0, 3) / 1e3
    levelling = rng.choice((-1.0, 1.0), 2) * point.levelling_arcmin * ARCMIN
    zeros = rng.choice((-1.0, 1.0), 2) * point.zero_arcmin * ARCMIN   # drawn after: the other studies keep theirs
    stand = StandErrors(dpsi=levelling[0], dtheta=levelling[1], dlambda1=zeros[0], dlambda2=zeros[1])
    return Truth(triad, stand, dR_m)


def _calibrate(point: StudyPoint, settings: StudySettings, seed: int) -> tuple[CalibrationResult, CalibrationResult,
                                                                                Nominal]:
    config = SimulationConfig(_truth(settings, seed, point), point.trajectory(), sample_rate_hz=settings.sample_rate_hz,
                              stand_accuracy=replace(STATED_ACCURACY, angle_zero_sigma_arcmin=point.zero_arcmin))
    config = replace(config, imperfections=replace(config.imperfections, noise_mg=settings.noise_mg))
    index = STUDIED.index(point.method)
    sim = simulate(config, np.random.default_rng((settings.base_seed, seed, 1 + index,
                                                  int(point.levelling_arcmin * 1e3), int(point.length_s * 1e3))))
    return METHODS[point.method].calibrate(sim.run), sim.truth, sim.run.meta.nominal()


def _one_seed(task: tuple[StudyPoint, StudySettings, int]) -> tuple[StudyPoint, _Sums]:
    point, settings, seed = task
    result, truth, nominal = _calibrate(point, settings, seed)
    values, sigmas, true = result.flat(), result.flat_sigma(), truth.flat()
    sums = _Sums(seeds=1)
    for group, (_, names) in GROUPS.items():
        for name in names:
            value, u = deviation(name, values.get(name), nominal), deviation_sigma(name, sigmas.get(name), nominal)
            t = deviation(name, true.get(name), nominal)
            if value is None or u is None or t is None:
                continue   # not observable by this method: not counted
            sums.squared_error[group] += (value - t) ** 2
            sums.squared_u[group] += u**2
            sums.count[group] += 1
            sums.inside += abs(value - t) <= settings.coverage_k * u
    return point, sums


def run_study(points: Iterable[StudyPoint], settings: StudySettings = StudySettings(), processes: int = 1,
              progress: Callable[[int, int], None] | None = None) -> list[StudyRow]:
    """Every point over settings.seeds seeds, in `processes` worker processes (1: in this one).
    progress(done, total) is called after each seed."""
    points = list(points)
    if processes < 1:
        raise StudyInputError(f"processes must be at least 1, got {processes}")
    tasks = [(p, settings, seed) for seed in range(settings.seeds) for p in points]
    sums = {p: _Sums() for p in points}

    def collect(outcomes: Iterable[tuple[StudyPoint, _Sums]]) -> None:
        for done, (point, part) in enumerate(outcomes, start=1):
            sums[point].add(part)
            if progress is not None:
                progress(done, len(tasks))

    if processes == 1:
        collect(map(_one_seed, tasks))
    else:
        with ProcessPoolExecutor(max_workers=processes) as pool:
            collect(pool.map(_one_seed, tasks))
    return [sums[p].row(p) for p in points]


def csv_header() -> list[str]:
    cols = ["method", "levelling_arcmin", "angle_zero_arcmin", "length_s", "duration_s", "seeds"]
    for group, (unit, _) in GROUPS.items():
        tag = unit.replace("%", "percent")
        cols += [f"{group}_rms_error_{tag}", f"{group}_rms_u_{tag}"]
    return [*cols, "within_U"]


def write_csv(path: str | Path, rows: Sequence[StudyRow]) -> Path:
    """One line per point (the columns of csv_header), written atomically."""
    lines = [",".join(csv_header())]
    for row in rows:
        p = row.point
        cells = [p.method, f"{p.levelling_arcmin:g}", f"{p.zero_arcmin:g}", f"{p.length_s:g}", f"{p.duration_s:g}",
                 str(row.seeds)]
        for group in GROUPS:
            figures = row.groups.get(group)
            cells += ["", ""] if figures is None else [f"{figures.rms_error:.6g}", f"{figures.rms_u:.6g}"]
        lines.append(",".join([*cells, f"{row.within_U:.4f}"]))
    with atomic_open(path) as out:
        out.write("\n".join(lines) + "\n")
    return Path(path)
