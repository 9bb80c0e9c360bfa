"""Step 7: the verdict per method; the results themselves are shown once, in the main window's Results tab."""
from __future__ import annotations

import html

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton

from triadcal.app.session.comparison import judge
from triadcal.app.session.multi_module import module_verdicts
from triadcal.app.session.verdict_reasons import reasons, summary
from triadcal.estimator.methods import METHODS
from triadcal.estimator.requirements import RequirementStatus
from triadcal.estimator.verdict import overall

from .common import StepPage


class ResultsPage(StepPage):
    show_results_requested = Signal()

    def __init__(self, controller):
        super().__init__(controller, "7. Results", (
            "The Results tab shows each estimate with its combined standard uncertainty u (type A and B) against "
            "the required accuracy: it passes when the expanded uncertainty U = k·u is within it, k the session's "
            "coverage factor. When both methods ran they stand side by side as in the seed's Table 5, with their "
            "differences; with a known fixture offset the dynamic dR is checked against it."))
        self.verdict = QLabel("")
        self.verdict.setWordWrap(True)
        self.verdict.setTextFormat(Qt.RichText)
        self.show_button = QPushButton("Show the &Results tab")
        self.show_button.clicked.connect(self.show_results_requested)
        self.verdicts: dict[str, str] = {}
        row = QHBoxLayout()
        row.addWidget(self.show_button)
        row.addStretch(1)
        layout = self.body()
        layout.addWidget(self.verdict)
        layout.addLayout(row)
        layout.addStretch(1)
        layout.addWidget(self.check)

    def initializePage(self) -> None:
        c = self.controller
        nominal, requirement, k = c.settings.nominal, c.settings.requirement(), c.settings.coverage_k
        if c.session.modules is not None:   # a session: each module's verdict
            self.verdicts = {s: overall(vs) for s, vs in module_verdicts(c.session.modules, requirement, k).items()}
            lines = [html.escape(f"{m}: {v}") for m, v in self.verdicts.items()]
        else:
            context = c.settings.reason_context(c.session.results)
            self.verdicts, lines = {}, []
            for method, result in c.session.results.items():
                if METHODS[method].truth:
                    continue
                verdicts = judge(result, nominal, requirement, k)
                self.verdicts[method] = overall(verdicts)
                why = summary(reasons(method, verdicts, result, context))
                lines.append(f"<b>{method}: {self.verdicts[method]}</b>"
                             + "".join(f"<br>&nbsp;&nbsp;– {html.escape(line)}" for line in why))
        self.verdict.setText("<br>".join(lines) or "no results")
        self.show_results_requested.emit()
        passed = bool(self.verdicts) and all(v == RequirementStatus.PASS for v in self.verdicts.values())
        what = "modules" if c.session.modules is not None else "methods"
        self.set_check(f"all {what} pass" if passed else
                       "some parameters miss the requirement: see the Results tab (you may still save)", passed)
