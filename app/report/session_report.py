"""One PDF for a multi-module session: the modules' verdicts and the shared stand errors on the
first page, then a section per module (its verdicts and uncertainty budget, as a single
module's report shows them; build.result_page)."""
from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages

from triadcal.app.session.multi_module import CalibratedSession, module_verdicts, stand_rows
from triadcal.app.session.report_units import format_value
from triadcal.estimator.atomic import atomic_open
from triadcal.estimator.calfile import software_version
from triadcal.estimator.requirements import RequirementStatus, StandRequirements
from triadcal.estimator.verdict import overall, rule_text

from .build import result_page
from .pages import key_values, page, table


def build_session_report(calibrated: CalibratedSession, out_path, requirement: StandRequirements, k: float, *,
                         operator: str = "", stand: str = "") -> Path:
    date = datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    footer_base = f"triadcal {software_version()}  ·  session {calibrated.session.folder.name}  ·  {date}"
    verdicts = module_verdicts(calibrated, requirement, k)
    pages = [_summary_page(calibrated, verdicts, requirement, k, operator, stand, date, f"{footer_base}  ·  page 1")]
    for serial, vs in verdicts.items():
        pages.append(result_page(calibrated.module_result(serial), vs, False, k, requirement,
                                 f"{footer_base}  ·  page {len(pages) + 1}", f"Module {serial}: dynamic method"))
    out_path = Path(out_path)
    metadata = {"Title": f"Calibration report, session {calibrated.session.folder.name}",
                "Creator": f"triadcal {software_version()}"}
    with atomic_open(out_path, "wb") as out, PdfPages(out, metadata=metadata) as pdf:
        for fig in pages:
            pdf.savefig(fig)
    return out_path


def _summary_page(calibrated, verdicts, requirement, k, operator, stand_name, date, footer):
    stand = calibrated.result.stand
    fig = page(f"Calibration report: session of {len(verdicts)} modules", footer)
    y = key_values(fig, [
        ("session folder", str(calibrated.session.folder)),
        ("operator", operator or "-"),
        ("stand", stand_name or "-"),
        ("date (UTC)", date),
        ("run", f"{stand.samples} samples, {stand.duration_s:.1f} s, dynamic method, every module on one stand"),
        ("pass rule", rule_text(k) + f" for a {requirement.accuracy_class_mg:g} mg triad, "
                                     f"±{requirement.range_g:g} g"),
    ], 0.925, "Session")
    rows = [["module", "verdict", "parameters failing or not assessed"]]
    for serial, vs in verdicts.items():
        bad = [v.name for v in vs if v.status not in (RequirementStatus.NOT_REQUIRED, RequirementStatus.PASS)]
        rows.append([serial, overall(vs), _listed(bad)])
    y = table(fig, rows, y, title="Modules", col_widths=[0.2, 0.15, 0.65], status_col=1,
              row_height=min(0.022, 0.4 / len(rows)))
    serials = list(stand.alone)
    rows = [["stand error (arcmin)", "session (fused)", *(f"{s} alone" for s in serials)]]
    rows += [[row.label, format_value(row.value, row.sigma), *(format_value(*row.alone[s]) for s in serials)]
             for row in stand_rows(stand)]
    first = 0.2
    widths = [first] + [(1 - first) / (len(rows[0]) - 1)] * (len(rows[0]) - 1)
    table(fig, rows, y, title="The stand's errors, shared: fused from every module's data", col_widths=widths,
          fontsize=6.5 if len(serials) > 4 else 7.5, row_height=0.022)
    return fig


def _listed(names: list[str], most: int = 6) -> str:
    """The names, or the first few and how many in all: one table row holds one line."""
    if len(names) <= most:
        return ", ".join(names) or "-"
    return f"{len(names)}: {', '.join(names[:most])}, ... (see the module's page)"
