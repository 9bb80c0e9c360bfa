"""One PDF for a multi-module session: the modules' verdicts and the shared stand errors on the
first page, then a section per module (its verdicts and uncertainty budget, as a single
module's report shows them; build.result_page)."""
from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from matplotlib.figure import Figure

from triadcal.app.session.multi_module import CalibratedSession, module_verdicts, stand_rows
from triadcal.app.session.report_units import format_value
from triadcal.estimator.calfile import software_version
from triadcal.estimator.requirements import RequirementStatus, StandRequirements
from triadcal.estimator.verdict import overall, rule_text

from .build import NOT_GIVEN, result_page
from .document import Document, save_pdf


def build_session_report(calibrated: CalibratedSession, out_path, requirement: StandRequirements, k: float, *,
                         operator: str = "", stand: str = "") -> Path:
    out_path = Path(out_path)
    save_pdf(session_pages(calibrated, requirement, k, operator=operator, stand=stand), out_path,
             f"Calibration report, session {calibrated.session.folder.name}", f"triadcal {software_version()}")
    return out_path


def session_pages(calibrated: CalibratedSession, requirement: StandRequirements, k: float, *,
                  operator: str = "", stand: str = "") -> list[Figure]:
    date = datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    doc = Document(f"triadcal {software_version()}  ·  session {calibrated.session.folder.name}  ·  {date}")
    verdicts = module_verdicts(calibrated, requirement, k)
    _summary_page(doc, calibrated, verdicts, requirement, k, operator, stand, date)
    for serial, vs in verdicts.items():
        result_page(doc, calibrated.module_result(serial), vs, False, k, requirement,
                    f"Module {serial}: dynamic method")
    return doc.figures


def _summary_page(doc, calibrated, verdicts, requirement, k, operator, stand_name, date):
    stand = calibrated.result.stand
    doc.page(f"Calibration report: session of {len(verdicts)} modules")
    doc.key_values("Session", [
        ("session folder", str(calibrated.session.folder)),
        ("operator", operator or NOT_GIVEN),
        ("stand", stand_name or NOT_GIVEN),
        ("date (UTC)", date),
        ("run", f"{stand.samples} samples, {stand.duration_s:.1f} s, dynamic method, every module on one stand"),
        ("pass rule", rule_text(k) + f" for a {requirement.accuracy_class_mg:g} mg triad, "
                                     f"±{requirement.range_g:g} g"),
    ])
    rows = [["module", "verdict", "parameters failing or not assessed"]]
    for serial, vs in verdicts.items():
        bad = [v.name for v in vs if v.status not in (RequirementStatus.NOT_REQUIRED, RequirementStatus.PASS)]
        rows.append([serial, overall(vs), _listed(bad)])
    doc.table(rows, [0.2, 0.15, 0.65], title="Modules", status_col=1, min_row=0.022)
    # One row per estimate, so that a session of any number of modules keeps the columns readable.
    errors = stand_rows(stand)
    rows = [["estimate", *(f"{row.label}, arcmin" for row in errors)],
            ["session (fused)", *(format_value(row.value, row.sigma) for row in errors)]]
    rows += [[f"{serial} alone", *(format_value(*row.alone[serial]) for row in errors)] for serial in stand.alone]
    doc.table(rows, [0.25, 0.25, 0.25, 0.25], title="The stand's errors, shared: fused from every module's data",
              min_row=0.022)


def _listed(names: list[str], most: int = 6) -> str:
    """The names, or the first few and how many in all; the module's page lists every one."""
    if len(names) <= most:
        return ", ".join(names) or "-"
    return f"{len(names)}: {', '.join(names[:most])}, ... (see the module's page)"
