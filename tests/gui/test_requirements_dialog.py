"""The requirements calculator tells its eq. 8 bound from the seed's rounded Table 2 figure."""
import math

from triadcal.app.gui.requirements_dialog import RequirementsDialog


def test_the_note_gives_eq_8_with_its_inputs_beside_table_2s_rounded_figure(qtbot):
    dialog = RequirementsDialog()
    qtbot.addWidget(dialog)
    rows = {dialog.table.item(r, 0).text(): dialog.table.item(r, 1).text() for r in range(dialog.table.rowCount())}
    # Seed case: d = 2' gives dW0 = g d, and eq. 8 dR = g dW0 / lambda'^2 at 75 deg/s.
    dW0_g = math.radians(2 / 60)
    dR_mm = 9.80665 * dW0_g / math.radians(75) ** 2 * 1e3
    assert rows["lever arm dR (at 75 deg/s)"] == f"{dR_mm:.3g}" == "3.33"
    note = dialog.note.text()
    assert f"× {dW0_g * 1e3:.3g} mg / (1.309 rad/s)² = 3.33 mm" in note
    # Table 2's 3.5 mm: eq. 8 on its rounded 0.6 mg with lambda' = 1.3 rad/s.
    assert f"{9.80665 * 0.6e-3 / 1.3**2 * 1e3:.3g} mm" == "3.48 mm" and "3.5 mm" in note and "(3.48 mm)" in note

    dialog.rate.setValue(150.0)  # twice the rate: a quarter of the lever arm
    assert f"(2.618 rad/s)² = {dR_mm / 4:.3g} mm" in dialog.note.text()
