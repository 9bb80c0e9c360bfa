"""Report units for the flat parameter names of estimator.results (Qt-free).

Results carry K in mV/g and W0 in mV; the engineer reads deviations from nominal:
dK in %, dW0 in mg (METHOD.md section 3). Angles stay in arcmin, dR in mm.
"""
from __future__ import annotations

from triadcal.estimator.model import AXES, MISALIGNMENT_NAMES

STAND_ERRORS = ("delta_psi", "delta_theta_c", "delta_lambda2")  # the stand's, estimated by the dynamic run
# Plot and table groups, in the order of the seed's Figs. 6-11.
GROUPS: dict[str, tuple[str, ...]] = {
    "bias dW0, mg": tuple(f"W0_{a}" for a in AXES),
    "scale factor dK, %": tuple(f"K_{a}" for a in AXES),
    "misalignment, arcmin": MISALIGNMENT_NAMES,
    "stand errors, arcmin": STAND_ERRORS,
    "lever arm dR, mm": tuple(f"dR_{a}" for a in AXES),
}

# The one display name of each flat parameter, as the engineer reads it everywhere (tables, plots,
# the report); deviations from nominal, in UNITS. ABSOLUTE_LABELS name a result's own K (mV/g) and W0
# (mV), as the uncertainty budget and seed Table 5 give them.
_GREEK = {"alpha": "α", "beta": "β", "gamma": "γ"}
LABELS = {**{f"W0_{a}": f"dW0 {a}" for a in AXES}, **{f"K_{a}": f"dK {a}" for a in AXES},
          **{n: _GREEK[n.split("_")[0]] + n.split("_")[1] for n in MISALIGNMENT_NAMES},
          "delta_psi": "δψ", "delta_theta_c": "δθc", "delta_lambda2": "δλ2",
          **{f"dR_{a}": f"dR {a}" for a in AXES}}
ABSOLUTE_LABELS = {**{f"W0_{a}": f"W0 {a}" for a in AXES}, **{f"K_{a}": f"K {a}" for a in AXES}}

UNITS = {**{f"W0_{a}": "mg" for a in AXES}, **{f"K_{a}": "%" for a in AXES},
         **{n: "arcmin" for n in MISALIGNMENT_NAMES},
         "delta_psi": "arcmin", "delta_theta_c": "arcmin", "delta_lambda2": "arcmin",
         **{f"dR_{a}": "mm" for a in AXES}}

DISPLAYED = tuple(name for names in GROUPS.values() for name in names)
# The two clocks (METHOD.md section 9): a dynamic result's, shown with its results, not plotted.
TIMING = ("offset_ms", "drift_ppm")
LABELS |= {"offset_ms": "angle offset", "drift_ppm": "clock drift"}
UNITS |= {"offset_ms": "ms", "drift_ppm": "ppm"}
RESULT_ROWS = DISPLAYED + TIMING


def label(name: str) -> str:
    """The display name of a flat parameter (a nonlinearity term K_xy and others keep their own)."""
    return LABELS.get(name, name)


def absolute_label(name: str) -> str:
    """The display name of a parameter in a result's own units (K x, W0 x; the others as label())."""
    return ABSOLUTE_LABELS.get(name, label(name))


def format_value(value: float | None, sigma: float | None = None, digits: int = 3) -> str:
    if value is None:
        return "not observable"
    text = f"{value:.{digits}f}"
    if sigma is not None:
        text += f" ± {sigma:.{digits}f}"
    return text
