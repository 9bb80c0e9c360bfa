"""Report units for the flat parameter names of estimator.results (Qt-free).

Results carry K in mV/g and W0 in mV; the engineer reads deviations from nominal:
dK in %, dW0 in mg (METHOD.md section 3). Angles stay in arcmin, dR in mm.
"""
from __future__ import annotations

from dataclasses import dataclass

from estimator.model import MISALIGNMENT_NAMES
from estimator.runfile import RunMeta

AXES = "xyz"

# Plot and table groups, in the order of the seed's Figs. 6-11.
GROUPS: dict[str, tuple[str, ...]] = {
    "bias dW0, mg": tuple(f"W0_{a}" for a in AXES),
    "scale factor dK, %": tuple(f"K_{a}" for a in AXES),
    "misalignment, arcmin": MISALIGNMENT_NAMES,
    "levelling, arcmin": ("delta_psi", "delta_theta_c", "delta_lambda2"),
    "lever arm dR, mm": tuple(f"dR_{a}" for a in AXES),
}

LABELS = {**{f"W0_{a}": f"dW0 {a}" for a in AXES}, **{f"K_{a}": f"dK {a}" for a in AXES},
          **{n: n for n in MISALIGNMENT_NAMES},
          "delta_psi": "dpsi", "delta_theta_c": "dtheta_c", "delta_lambda2": "dlambda2",
          **{f"dR_{a}": f"dR {a}" for a in AXES}}

UNITS = {**{f"W0_{a}": "mg" for a in AXES}, **{f"K_{a}": "%" for a in AXES},
         **{n: "arcmin" for n in MISALIGNMENT_NAMES},
         "delta_psi": "arcmin", "delta_theta_c": "arcmin", "delta_lambda2": "arcmin",
         **{f"dR_{a}": "mm" for a in AXES}}

DISPLAYED = tuple(name for names in GROUPS.values() for name in names)


@dataclass(frozen=True)
class Nominal:
    K_mV_per_g: tuple[float, float, float] = (174.0, 174.0, 174.0)
    W0_mV: tuple[float, float, float] = (1500.0, 1500.0, 1500.0)

    @classmethod
    def of(cls, meta: RunMeta) -> "Nominal":
        return cls(tuple(meta.K_nominal_mV_per_g), tuple(meta.W0_nominal_mV))


def to_display(name: str, value: float | None, nominal: Nominal) -> float | None:
    """A flat value in report units: dK %, dW0 mg; others unchanged."""
    if value is None:
        return None
    if name.startswith("K_") and len(name) == 3:
        k = nominal.K_mV_per_g[AXES.index(name[2])]
        return (value / k - 1.0) * 100.0
    if name.startswith("W0_"):
        i = AXES.index(name[3])
        return (value - nominal.W0_mV[i]) / nominal.K_mV_per_g[i] * 1e3
    return value


def sigma_to_display(name: str, sigma: float | None, nominal: Nominal) -> float | None:
    """A 1-sigma in report units (a scale, so no offset)."""
    if sigma is None:
        return None
    if name.startswith("K_") and len(name) == 3:
        return sigma / nominal.K_mV_per_g[AXES.index(name[2])] * 100.0
    if name.startswith("W0_"):
        return sigma / nominal.K_mV_per_g[AXES.index(name[3])] * 1e3
    return sigma


def format_value(value: float | None, sigma: float | None = None, digits: int = 3) -> str:
    if value is None:
        return "not observable"
    text = f"{value:.{digits}f}"
    if sigma is not None:
        text += f" ± {sigma:.{digits}f}"
    return text
