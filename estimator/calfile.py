"""The module's calibration file: one calibration result plus who, when, where and how.

The JSON is the result format of METHOD.md section 8 with one more key, `calibration`,
that holds the record (serial number, operator, stand, date, software version), the
units of every key and the compact firmware form

    f = C · (W - b)        f in g, W in the run's output unit u (mV or counts), C in g/u, b in u

with C = (diag(K)·M)^-1 and b = W0: the exact inverse of the linear part of the sensor
model (METHOD.md section 3). The nonlinearity n(f) is not in the firmware form; the file
states the largest error that neglecting it makes at 1 g, and `CalibrationFile.apply`
removes it by fixed-point iteration. See docs/calibration-file.md.

Every calibration is checked when it is made or read: against a MEMS triad's physical bounds
(cal_bounds.py) and, when the file carries one, against its content hash (calfile_hash.py).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .cal_bounds import calibration_problem
from .calfile_hash import HASH_KEY, content_sha256
from .jsonfile import read_json, write_json
from .model import MISALIGNMENT_NAMES, TriadParams
from .results import CalibrationResult, ResultFileError
from .trajectory import STATIC_PLANS

CALIBRATION_KEY = "calibration"
CALIBRATION_FORMAT = "accel-triad-calibration/1"


def key_units(output_unit: str) -> dict[str, str]:
    """The unit of every key, `output_unit` the module's (the result keys K_mV_per_g and W0_mV
    keep METHOD.md section 8's names, which predate counts; their unit is the one given here)."""
    return {"K_mV_per_g": f"{output_unit}/g", "W0_mV": output_unit, "misalignment_arcmin": "arcmin",
            "nonlinearity_per_g": "1/g", "stand": "arcmin", "delta_R_mm": "mm",
            "firmware.C": f"g/{output_unit}", "firmware.b": output_unit, "duration_s": "s"}

# Fixed-point steps of the nonlinear inverse: each shrinks the error by about |K_ij|·|f|,
# 1e-3 or less for a MEMS triad, so three steps reach float precision.
NONLINEAR_ITERATIONS = 4
CONVERGED_G = 1e-6  # the last step of a converging iteration is about 1e-12 g; a larger one means divergence


def parse_date_utc(text: str) -> datetime:
    """A record's date: ISO 8601 with a UTC offset of zero (`2026-12-13T20:00:05Z`); ValueError otherwise."""
    try:
        date = datetime.fromisoformat(text)
    except (TypeError, ValueError):
        date = None
    offset = date.utcoffset() if date is not None else None
    if date is None or offset is None or offset.total_seconds() != 0:
        raise ValueError(f"{text!r} is not an ISO 8601 UTC date such as 2026-12-13T20:00:05Z")
    return date.astimezone(UTC)


def software_version() -> str:
    try:
        return version("triadcal")
    except PackageNotFoundError:
        return "unknown"


@dataclass(frozen=True)
class CalibrationRecord:
    """Who calibrated which module, where, when and with what."""

    serial: str
    operator: str
    stand: str
    date_utc: str
    software_version: str
    output_unit: str = "mV"
    run_file: str | None = None
    temperature_C: float | None = None  # the run's mean temp_C; None: the module reported none

    @classmethod
    def now(cls, serial: str, operator: str, stand: str, *, output_unit: str = "mV",
            run_file: str | None = None, temperature_C: float | None = None,
            clock: Callable[[], datetime] = lambda: datetime.now(UTC)) -> CalibrationRecord:
        stamp = clock().astimezone(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
        return cls(serial, operator, stand, stamp, software_version(), output_unit, run_file, temperature_C)


@dataclass(frozen=True)
class FirmwareCorrection:
    """f = C · (W - b): the linear inverse of the sensor model, for firmware."""

    C: np.ndarray
    b: np.ndarray

    @classmethod
    def from_triad(cls, triad: TriadParams) -> FirmwareCorrection:
        return cls(C=np.linalg.inv(np.diag(triad.K) @ triad.M), b=triad.W0.copy())

    def apply(self, outputs: npt.ArrayLike) -> np.ndarray:
        f: np.ndarray = (np.asarray(outputs, dtype=float) - self.b) @ self.C.T
        return f


@dataclass(frozen=True)
class CalibrationFile:
    result: CalibrationResult
    record: CalibrationRecord
    # False: read from a file written before calibration files carried their content hash
    hashed: bool = field(default=True, compare=False)

    def __post_init__(self) -> None:
        self.triad()  # a file that cannot correct outputs is refused at once
        problem = calibration_problem(self.result.values, self.result.nominal())
        if problem is not None:
            raise ResultFileError(f"calibration of {self.record.serial}: {problem}")

    def triad(self) -> TriadParams:
        try:
            return self.result.triad()
        except ValueError as exc:
            raise ResultFileError(f"calibration of {self.record.serial}: {exc}") from None

    def unhashed_note(self, where: str) -> str | None:
        """One line for a file without a content hash (accepted: older files have none)."""
        if self.hashed:
            return None
        return (f"{where} carries no content hash (written before triadcal checked them): its values are "
                "within a MEMS triad's bounds, but edits since it was written cannot be told")

    @property
    def unobservable(self) -> list[str]:
        """Angles the method could not observe; the correction takes them as zero."""
        return [n for n in MISALIGNMENT_NAMES if self.result.values.misalignment_arcmin.get(n) is None]

    def firmware(self) -> FirmwareCorrection:
        return FirmwareCorrection.from_triad(self.triad())

    def apply(self, outputs: npt.ArrayLike, *, nonlinear: bool = True) -> np.ndarray:
        """Specific force in g from outputs (n, 3): the firmware form, then the nonlinearity removed.

        From W = diag(K)(M f + n(f)) + W0:  f = M^-1 (diag(K)^-1 (W - W0) - n(f)), iterated from the
        linear solution.
        """
        triad = self.triad()
        f_linear = self.firmware().apply(outputs)
        if not nonlinear or not np.any(triad.nonlinearity):
            return f_linear
        m_inv = np.linalg.inv(triad.M)
        scaled = (np.asarray(outputs, dtype=float) - triad.W0) / triad.K
        f = f_linear
        for _ in range(NONLINEAR_ITERATIONS):
            f, previous = (scaled - f * (f @ triad.nonlinearity.T)) @ m_inv.T, f
        step = np.abs(f - previous).max(axis=1)
        diverged = ~(step <= CONVERGED_G)
        if diverged.any():
            row = int(np.argmax(diverged))
            raise ResultFileError(
                f"calibration of {self.record.serial}: its nonlinearity (largest |K_ij| "
                f"{np.abs(triad.nonlinearity).max():.3g} 1/g) makes the correction diverge at sample {row + 1} "
                f"(|f| {np.linalg.norm(f_linear[row]):.3g} g); refusing to write an output that is not specific force")
        return f

    def linear_error_at_1g_mg(self) -> float:
        """Largest |f_linear - f| over the 26 face, edge and corner directions at 1 g, in mg."""
        triad = self.triad()
        if not np.any(triad.nonlinearity):
            return 0.0
        up = np.array(sorted({tuple(d) for d in STATIC_PLANS[24]} | {tuple(-np.array(d)) for d in STATIC_PLANS[24]}),
                      dtype=float)
        up /= np.linalg.norm(up, axis=1, keepdims=True)
        outputs = (up @ triad.M.T + up * (up @ triad.nonlinearity.T)) * triad.K + triad.W0
        return float(np.abs(self.firmware().apply(outputs) - up).max() * 1e3)

    def to_json(self) -> dict[str, Any]:
        doc = self.result.to_json()
        fw = self.firmware()
        r = self.record
        doc[CALIBRATION_KEY] = {
            "format": CALIBRATION_FORMAT,
            "serial": r.serial, "operator": r.operator, "stand": r.stand, "date_utc": r.date_utc,
            "software": {"name": "triadcal", "version": r.software_version},
            "output_unit": r.output_unit, "run_file": r.run_file, "temperature_C": r.temperature_C,
            "units": key_units(r.output_unit),
            "unobservable_taken_as_zero": self.unobservable,
            "firmware": {
                "model": "f_g = C * (W - b)  (matrix times vector)",
                "C": fw.C.tolist(),
                "b": fw.b.tolist(),
                "nonlinearity_neglected_max_error_at_1g_mg": self.linear_error_at_1g_mg(),
            },
        }
        doc[CALIBRATION_KEY][HASH_KEY] = content_sha256(doc, CALIBRATION_KEY)
        return doc

    @classmethod
    def from_json(cls, doc: Any, where: str = "calibration file") -> CalibrationFile:
        if not isinstance(doc, dict):
            raise ResultFileError(f"{where}: a calibration file must be a JSON object")
        block = doc.get(CALIBRATION_KEY)
        if not isinstance(block, dict):
            raise ResultFileError(f"{where}: missing key '{CALIBRATION_KEY}': a bare result, not a calibration "
                                  f"file (triadcal report RUN.csv --results {where} --serial SN "
                                  f"--calibration-file CAL.json makes one)")
        if block.get("format") != CALIBRATION_FORMAT:
            raise ResultFileError(f"{where}: key 'calibration.format' is {block.get('format')!r}, "
                                  f"expected {CALIBRATION_FORMAT!r}")
        for key in ("serial", "operator", "stand", "date_utc"):
            if not isinstance(block.get(key), str):
                raise ResultFileError(f"{where}: key 'calibration.{key}' must be a string")
        try:
            parse_date_utc(block["date_utc"])
        except ValueError as exc:
            raise ResultFileError(f"{where}: key 'calibration.date_utc' is {exc}") from None
        software: Any = block.get("software") if isinstance(block.get("software"), dict) else {}
        temperature = block.get("temperature_C")  # absent in files written before it was kept
        if temperature is not None and not (isinstance(temperature, (int, float)) and not isinstance(temperature, bool)
                                            and -100.0 <= temperature <= 200.0):
            raise ResultFileError(f"{where}: key 'calibration.temperature_C' must be null or a temperature in "
                                  f"-100..200 deg C, got {temperature!r}")
        record = CalibrationRecord(block["serial"], block["operator"], block["stand"], block["date_utc"],
                                   str(software.get("version", "unknown")), str(block.get("output_unit", "mV")),
                                   block.get("run_file"), None if temperature is None else float(temperature))
        result = CalibrationResult.from_json({k: v for k, v in doc.items() if k != CALIBRATION_KEY}, where)
        stated = block.get(HASH_KEY)
        try:
            cal = cls(result, record, hashed=stated is not None)
        except ResultFileError as exc:
            raise ResultFileError(f"{where}: {exc}") from None
        # after every other check, so that a value out of bounds is named as such
        if stated is not None and stated != content_sha256(doc, CALIBRATION_KEY):
            raise ResultFileError(f"{where}: key 'calibration.{HASH_KEY}' does not match the file's content: it was "
                                  "changed after it was written; use the file as written, or calibrate again")
        return cal

    def save(self, path: str | Path) -> Path:
        return write_json(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> CalibrationFile:
        return cls.from_json(read_json(path, ResultFileError), Path(path).name)
