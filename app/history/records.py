"""A calibration as its database rows, derived from its calibration file, and the check that
rows read back are still what their file says (nothing altered or forged outside triadcal)."""
from __future__ import annotations

from dataclasses import dataclass

from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.errors import InputError
from triadcal.estimator.results import unit_of

from .errors import HistoryError
from .fingerprint import document_sha256
from .shown import shown

_REFUSED = "refused: have the database's owner remove it"


@dataclass(frozen=True)
class Record:
    """A calibration as its rows, to copy it from one database into another without loss."""

    module: dict
    calibration: dict  # every column but the id
    parameters: list[dict]  # every column but the calibration's id


def record_of(cal: CalibrationFile, *, station: str | None, report_file: str | None,
              run_sha256: str | None) -> Record:
    """The rows that store one calibration file."""
    document = cal.to_json()
    columns, parameters = _restated(cal)
    return Record(module={"serial": cal.record.serial, "first_seen_utc": cal.record.date_utc},
                  calibration={**columns, "document": document, "report_file": report_file, "station": station,
                               "run_sha256": run_sha256, "content_sha256": document_sha256(document)},
                  parameters=parameters)


def _restated(cal: CalibrationFile) -> tuple[dict, list[dict]]:
    """The columns and the parameter rows that restate a calibration file: a stored row must agree on each."""
    r, res = cal.record, cal.result
    sigmas = res.flat_sigma()
    columns = {"serial": r.serial, "date_utc": r.date_utc, "method": res.method, "operator": r.operator,
               "stand": r.stand, "software_version": r.software_version, "duration_s": res.duration_s,
               "samples": res.samples, "run_file": r.run_file}
    return columns, [{"name": name, "value": value, "sigma": sigmas.get(name), "unit": unit_of(name),
                      "position": position} for position, (name, value) in enumerate(res.flat().items())]


def verified(where, row, parameters: list[dict]) -> CalibrationFile:
    """The calibration file of a stored row (with its `id` and `document`), refused in one line naming
    the record unless its content hash, its columns and its parameter rows all match the file."""
    station = f" (station {shown(row['station'])})" if row["station"] else ""
    name = f"{where}: calibration {row['id']} of {shown(str(row['serial']))}{station}"
    document = row["document"]
    if document_sha256(document) != row["content_sha256"]:
        raise HistoryError(f"{name}: its content does not match its content_sha256 (altered or forged outside "
                           f"triadcal); {_REFUSED}")
    try:
        cal = CalibrationFile.from_json(document, f"{name}: its calibration file")
    except InputError as exc:
        raise HistoryError(str(exc)) from None
    columns, derived = _restated(cal)
    differing = [k for k, value in columns.items() if row[k] != value]
    if differing:
        raise HistoryError(f"{name}: its {', '.join(differing)} differ from its calibration file; {_REFUSED}")
    if _numbers(parameters) != _numbers(derived):
        raise HistoryError(f"{name}: its parameter rows differ from its calibration file; {_REFUSED}")
    return cal


def _numbers(parameters: list[dict]) -> dict[str, tuple]:
    return {p["name"]: (p["value"], p["sigma"]) for p in parameters}
