"""Step 7: estimates ± sigma with pass/fail; static and dynamic side by side; dR check."""
from __future__ import annotations

from ..results_panel import ResultsPanel
from .common import StepPage


class ResultsPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "7. Results", (
            "Each estimate with its 1-sigma against the required accuracy (pass when the sigma is within it). When "
            "both methods ran they stand side by side as in the seed's Table 5, with their differences; with a known "
            "fixture offset the dynamic dR is checked against it."))
        self.panel = ResultsPanel()
        layout = self.body()
        layout.addWidget(self.panel, 1)
        layout.addWidget(self.check)

    def initializePage(self) -> None:
        c = self.controller
        self.panel.show_results(c.session.results, c.settings.nominal, c.settings.requirement(), c.settings.known_dR_mm)
        verdicts = self.panel.verdicts
        self.set_check("all methods pass" if verdicts and all(verdicts.values()) else
                       "some parameters miss the requirement: see the table (you may still save)",
                       all(verdicts.values()))
