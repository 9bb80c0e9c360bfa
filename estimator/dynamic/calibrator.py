"""The dynamic method, streaming: chunks of any size in, the current estimate out.

Filter steps sit on a fixed time grid (options.step_hz) from the first sample, each at
the last sample not after its grid time, and a step runs once the data reach half a rate
window past the step after it (its look-ahead). So the estimates depend on the data only,
not on how they were chunked: a file and a live stream give the same track.
"""
from __future__ import annotations

import contextlib
import dataclasses
import itertools
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..atomic import atomic_open
from ..budget import MethodicalBudget, methodical_budget
from ..dwell import CalibrationInputError
from ..errors import InputError
from ..model import ARCMIN, ARCSEC, DEG, platter_acceleration
from ..results import CalibrationResult
from ..runfile import RunData, RunFileError, RunMeta
from ..uncertainty import UncertaintyBudget
from .blocks import Projection, StepSums, base_rotation, platter_rate_of_readings, reading_motion, step_sums
from .errormodel import b1_linearised, b2_linearised
from .filter import ErrorStateFilter
from .layout import (
    I_DLAMBDA2,
    I_DPSI,
    LEVEL_DEPENDENT,
    N_TIMING,
    NOT_SEPARABLE_NOTE,
    SL_ANGLES,
    SL_W0,
    THERMAL_NAMES,
    model_names,
    parameter_names,
    parameter_set,
    prior_sigma,
    report_offset,
    report_scale,
    thermal_slice,
)
from .noise import NoiseMeter
from .thermal import TemperatureLine, observed, step_means, summary, temperature_item
from .timing import MAX_LAG_S, REFRESH_S, LaggedSums, LagLine, b2_lag_matrices, b2_lag_rate, timing_columns
from .track import EstimateTrack, LatestStep, Regime, StepLog, TrackCsvWriter

# The stand's levelling and sensor offsets are states of the filter and the level reading's
# sigma is its measurement noise: what a static method takes as type B is inside this type A.
DYNAMIC_BUDGET_NOTE = ("type A: the filter's covariance, which already holds the stand's levelling, its sensor "
                       "offsets (estimated states) and the level reading's sigma")

Samples = tuple[np.ndarray, np.ndarray, np.ndarray]  # t (n,), angles in rad (n, 2), outputs (n, 3)
TemperatureSamples = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]  # and temp_C (n,) or None
AnySamples = Samples | TemperatureSamples


class TimingError(InputError):
    """The two streams' timing is beyond what the filter can pull in; the message says what to fix."""


# Bad timing shows as innovations far above their expected size (mean NIS per component; an
# honest run is near 1) or a drift beyond any crystal's (an RC oscillator's 1 %).
NIS_LIMIT = 10.0
DRIFT_LIMIT = 2e-3


@dataclass(frozen=True)
class DynamicOptions:
    step_hz: float = 100.0              # filter steps per second (B1 integrates at the sample rate)
    rate_half_window_s: float = 0.05    # rates from readings +-this far apart (angle noise vs. curvature)
    noise_mg: float | None = None       # output white noise per sample; None: measured from the run
    angle_noise_arcsec: float | None = None  # angle-sensor noise; None: measured from the run
    warmup_s: float = 0.5               # data before the first step, for the noise levels
    still_rate_deg_s: float = 0.5       # below this platter rate a step counts as regime I
    velocity_floor_mps: float = 1e-5    # B1/B2 mismatch floor in z_V's noise
    refine: bool = True                 # result(): an open-loop pass over the recorded data at the live estimate
    min_samples_per_step: int = 5       # fewer filter steps at low sample rates
    estimate_timing: bool = True        # estimate the two clocks' offset and drift (METHOD.md 9)
    angle_offset_ms: float = 0.0        # the offset's start value (with estimate_timing=False: the known one)
    clock_drift_ppm: float = 0.0        # the drift's start value (likewise)
    assumed_delay_s: float = 1e-5       # residual angle delay for the budget without estimate_timing (seed: 10 us)
    prior_scale: float = 1.0            # widens layout.PRIOR_SIGMA (the deviations expected before the run)
    nonlinearity: bool = False          # estimate the nine K_ij too (27 parameters; docs/dynamic.md)


@dataclass(frozen=True)
class DynamicSnapshot:
    t_s: float
    regime: Regime
    values: dict[str, float | None]      # ParameterSet.flat() names, report units
    sigma: dict[str, float | None]


@dataclass(frozen=True)
class _Batch:
    """A batch of filter steps' inputs: ends[0] is where the batch starts, ends[j + 1] where its
    step j ends (the last one the look-ahead); the data sums of each step and B2's readings at
    each end."""

    first: int               # the batch's first step, counted in the call's steps
    ends: np.ndarray         # buffer indices
    sums: StepSums
    lagged: LaggedSums
    c0: np.ndarray
    w: np.ndarray
    lag_matrices: np.ndarray
    dtemp: np.ndarray | None   # each step's mean temperature less the reference, degC


class DynamicCalibrator:
    def __init__(self, meta: RunMeta, options: DynamicOptions = DynamicOptions(), reference: np.ndarray | None = None,
                 track: StepLog | None = None, temperature: bool = False, temperature_ref_C: float | None = None):
        """The live filter (closed loop from the nominal values), or with `reference` (internal
        units, layout.parameter_names(options.nonlinearity, temperature)) the open-loop refinement pass
        linearised there. track: where the steps go (default: an EstimateTrack, every step kept).
        temperature: every chunk comes with temp_C and the filter estimates k_T (thermal.py);
        temperature_ref_C: the temperature W0 refers to (default: the warm-up's; the refinement
        pass takes the live pass's)."""
        if abs(options.angle_offset_ms) * 1e-3 >= MAX_LAG_S:
            raise TimingError(f"the start offset angle_offset_ms (--angle-offset-ms) must be within "
                              f"+-{MAX_LAG_S * 1e3:g} ms, the lag the filter follows; got {options.angle_offset_ms:g}: "
                              f"shift the angle stamps by the known part first")
        self.meta = meta
        self.options = options
        self.nominal = meta.nominal()
        names = parameter_names(options.nonlinearity, temperature)
        self._n_model = len(model_names(options.nonlinearity))
        self._thermal = thermal_slice(names)
        if reference is not None and temperature and temperature_ref_C is None:
            raise ValueError("the refinement pass with a temperature needs the live pass's temperature_ref_C")
        if reference is not None and len(reference) != len(names):
            raise ValueError(f"reference has {len(reference)} parameters, the options ask for {len(names)}")
        start = np.concatenate([np.zeros(len(names) - N_TIMING),
                                [options.angle_offset_ms * 1e-3, options.clock_drift_ppm * 1e-6]])
        prior = prior_sigma(options.nonlinearity, temperature) * options.prior_scale
        if not options.estimate_timing:
            prior[-N_TIMING:] = 0.0       # held at the given values
        self.filter = ErrorStateFilter(start if reference is None else reference, prior, closed_loop=reference is None)
        self._fixed_projection = None if reference is None else Projection.at(self.filter.p[:self._n_model],
                                                                              self.nominal)
        self._lag = LagLine(float(self.filter.p[-N_TIMING]), float(self.filter.p[-1]))
        # Phi and H2 of a step, timing columns last, filled in place.
        self._phi, self._h2 = np.zeros((3, len(names))), np.zeros((3, len(names)))
        self.lag_clipped = False              # the lag line reached +-MAX_LAG_S
        self._nis = [0.0, 0]                  # sum and count of the z_V innovations' NIS in regime II
        # The live filter keeps the raw data for the refinement pass of result().
        self._recorded: list[TemperatureSamples] | None = (
            [] if (options.refine and reference is None) else None)
        self._step_hz: float | None = None    # set from the sample rate of the warm-up
        self.separable = meta.level_check is not None
        self.track: StepLog = EstimateTrack(names) if track is None else track
        # Internal to report units, and NaN over what the motion alone cannot separate.
        self._report_offset = report_offset(self.nominal, names)
        self._report_scale = report_scale(self.nominal, names)
        self._sigma_scale = self._report_scale.copy()
        if not self.separable:
            hidden = [names.index(n) for n in LEVEL_DEPENDENT]
            self._report_offset[hidden] = self._report_scale[hidden] = self._sigma_scale[hidden] = np.nan
        if not options.estimate_timing:
            self._sigma_scale[-N_TIMING:] = np.nan   # given, not estimated: no sigma
        self._t = np.empty(0)
        self._angles = np.empty((0, 2))
        self._outputs = np.empty((0, 3))      # W - W0_nominal, mV (open loop: less the reference's k_T drift)
        self._temp: np.ndarray | None = np.empty(0) if temperature else None
        self._temp_line = None if temperature_ref_C is None else TemperatureLine(temperature_ref_C)
        self._anchor: int | None = None       # buffer index where the last step ended
        self._t_first: float | None = None
        self._next_grid = 0                   # index of the next grid time
        self._noise = NoiseMeter()
        self._v1 = np.zeros(3)
        self._samples = 0
        self._peak_rate = 0.0
        self._levels = (np.zeros(3), 0.0)

    # --- streaming -------------------------------------------------------------
    def update(self, t_s: npt.ArrayLike, angles_rad: npt.ArrayLike,
               outputs: npt.ArrayLike, temp_C: npt.ArrayLike | None = None) -> DynamicSnapshot | None:
        t = np.asarray(t_s, dtype=float).reshape(-1)
        angles = np.asarray(angles_rad, dtype=float).reshape(-1, 2)
        outputs = np.asarray(outputs, dtype=float).reshape(-1, 3)
        if not (len(t) == len(angles) == len(outputs)):
            raise ValueError(f"chunk lengths differ: t {len(t)}, angles {len(angles)}, outputs {len(outputs)}")
        temp = self._chunk_temperature(temp_C, len(t))
        if len(t) == 0:
            return None
        if np.any(np.diff(t) <= 0) or (len(self._t) and t[0] <= self._t[-1]):
            raise ValueError("sample times must increase strictly across and within chunks")
        if self._t_first is None:
            self._t_first = float(t[0])
        self._samples += len(t)
        if self._recorded is not None:
            self._recorded.append((t.copy(), angles.copy(), outputs.copy(), None if temp is None else temp.copy()))
        self._t = np.concatenate([self._t, t])
        self._angles = np.concatenate([self._angles, angles])
        self._outputs = np.concatenate([self._outputs, outputs - self.nominal.W0 - self._reference_drift(temp)])
        if temp is not None:
            assert self._temp is not None  # a temperature chunk only where the filter takes one
            self._temp = np.concatenate([self._temp, temp])
        steps_before = len(self.track)
        ends = self._ready_steps()
        if len(ends) and self._anchor is None:
            self._start(int(ends[0]))
            ends = ends[1:]
        if len(ends) > 1:
            self._run_steps(ends)
        if len(self.track) == steps_before:
            return None
        self._trim()
        return self.snapshot()

    def _chunk_temperature(self, temp_C: npt.ArrayLike | None, n: int) -> np.ndarray | None:
        if (temp_C is None) != (self._temp is None):
            raise ValueError("a filter made with temperature=True takes temp_C with every chunk, and only it")
        if temp_C is None:
            return None
        temp = np.asarray(temp_C, dtype=float).reshape(-1)
        if len(temp) != n:
            raise ValueError(f"chunk lengths differ: t {n}, temp_C {len(temp)}")
        return temp

    def _reference_drift(self, temp: np.ndarray | None) -> np.ndarray | float:
        """The open loop's outputs are taken at the reference's k_T: its drift (mV) comes off them."""
        if temp is None or self.filter.closed_loop:
            return 0.0
        assert self._thermal is not None and self._temp_line is not None  # the refinement pass has both
        k_T_mV = self.filter.p[self._thermal] * self.nominal.K
        drift: np.ndarray = (temp - self._temp_line.reference_C)[:, None] * k_T_mV
        return drift

    def _step_time(self, k: int | np.ndarray) -> float | np.ndarray:
        o = self.options
        assert self._t_first is not None and self._step_hz is not None  # set by the warm-up
        return self._t_first + max(o.warmup_s, o.rate_half_window_s) + k / self._step_hz

    def _choose_step_rate(self) -> bool:
        """options.step_hz, or fewer steps if the warm-up's sample rate gives too few samples a step."""
        o = self.options
        assert self._t_first is not None  # set by the first chunk
        first_step = self._t_first + max(o.warmup_s, o.rate_half_window_s)
        if self._t[-1] <= first_step:
            return False
        n = int(np.searchsorted(self._t, first_step, side="right"))
        rate = (n - 1) / (self._t[n - 1] - self._t[0]) if n > 1 else o.step_hz * o.min_samples_per_step
        self._step_hz = min(o.step_hz, rate / o.min_samples_per_step)
        return True

    def _ready_steps(self) -> np.ndarray:
        """Buffer indices where the ready steps end (strictly increasing, after the anchor).

        The last one is a look-ahead: its data give the step before it its Phi
        (errormodel.b1_linearised), and it runs itself once the next one is ready.
        """
        o = self.options
        if self._step_hz is None and not self._choose_step_rate():
            return np.empty(0, dtype=int)
        latest = (self._t[-1] - o.rate_half_window_s - MAX_LAG_S) - self._step_time(0)
        last_k = int(np.floor(latest * self._step_hz + 1e-9))
        if last_k < self._next_grid:
            return np.empty(0, dtype=int)
        grid = self._step_time(np.arange(self._next_grid, last_k + 1))
        self._next_grid = last_k
        ends = np.searchsorted(self._t, grid, side="right") - 1
        ends = np.unique(ends)
        if self._anchor is not None:
            ends = ends[ends > self._anchor]
        return ends

    def _projection(self, dtemp_C: float = 0.0) -> Projection:
        """The blocks at the estimate; with k_T, its biases at dtemp_C from the reference temperature."""
        if self._fixed_projection is not None:
            return self._fixed_projection
        p = self.filter.p[:self._n_model]
        if self._thermal is not None and dtemp_C:
            p = p.copy()
            p[SL_W0] += self.filter.p[self._thermal] * dtemp_C
        return Projection.at(p, self.nominal)

    def _b2_inputs(self, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """C0, the platter rate and B2's lag matrices (timing.b2_lag_matrices) at the step ends, from the
        readings along the lag line."""
        at, clipped = self._lag.reading_times(self._t[ends])
        self.lag_clipped |= clipped
        h = self.options.rate_half_window_s
        now, rate, acc = reading_motion(*self._readings_around(at, h), at, h)
        w = platter_rate_of_readings(now, rate)
        w_dot = platter_acceleration(now[:, 1], rate[:, 0], rate[:, 1], acc[:, 0], acc[:, 1])
        c0 = base_rotation(now)
        return c0, w, b2_lag_matrices(c0, w, w_dot)

    def _angles_at_samples(self, start: int, stop: int) -> np.ndarray:
        """The readings that belong to samples start..stop-1: at t + L_b(t), interpolated.

        Steps use samples at least a rate window and MAX_LAG_S before the last one, so the
        times are inside the buffer: interpolation, never extrapolation, whatever the chunking."""
        if self._lag.offset_s == 0.0 and self._lag.drift == 0.0:
            return self._angles[start:stop]
        at, clipped = self._lag.reading_times(self._t[start:stop])
        self.lag_clipped |= clipped
        t, angles = self._readings_around(at, 0.0)
        return np.stack([np.interp(at, t, angles[:, k]) for k in (0, 1)], axis=-1)

    def _readings_around(self, at: np.ndarray, margin_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The buffer's times and readings that interpolation at `at` +- margin_s needs: np.interp
        copies a column of all it is given, and a whole file's buffer is a whole file."""
        lo = max(int(np.searchsorted(self._t, float(at.min()) - margin_s)) - 1, 0)
        hi = int(np.searchsorted(self._t, float(at.max()) + margin_s)) + 1
        return self._t[lo:hi], self._angles[lo:hi]

    def _velocity_noise(self, angle_var: np.ndarray) -> np.ndarray:
        """Variance of each component of B2's velocity error, (m/s)^2, per step."""
        o = self.options
        if o.angle_noise_arcsec is not None:
            angle_var = np.full_like(angle_var, (o.angle_noise_arcsec * ARCSEC) ** 2)
        rate_var = angle_var / (2 * o.rate_half_window_s**2)
        var: np.ndarray = rate_var * float(self.nominal.R_m @ self.nominal.R_m) + o.velocity_floor_mps**2
        return var

    def _force_noise_var(self, output_var: np.ndarray) -> np.ndarray:
        """Variance of the specific-force noise per axis, g^2 (the mean over the axes), per step."""
        if self.options.noise_mg is not None:
            return np.full(len(output_var), (self.options.noise_mg * 1e-3) ** 2)
        var: np.ndarray = np.mean(output_var / np.square(self.nominal.K), axis=1)
        return var

    def _start(self, end: int) -> None:
        c0, w, lag_matrices = self._b2_inputs(np.array([end]))
        out_var, ang_var = self._noise.cumulative(self._outputs, self._angles, np.array([end]))
        self._levels = (out_var[0], float(ang_var[0]))
        if self._temp is not None and self._temp_line is None:
            self._temp_line = TemperatureLine(float(np.mean(self._temp[:end + 1])))
        x = self._projection()
        v2, self._h2[:, :self._n_model] = b2_linearised(c0[0], w[0], x)
        timing_columns(b2_lag_rate(lag_matrices[0], x), float(self._t[end]), self._h2[:, -N_TIMING:])
        self.filter.start(self._h2, float(self._velocity_noise(ang_var)[0]))
        self._v1 = v2.copy()
        level = self.meta.level_check
        if level is not None:
            self._v1 -= self.filter.level_update(level.delta_psi_minus_delta_lambda2_arcmin * ARCMIN,
                                                 level.sigma_arcmin * ARCMIN)
        self._anchor = end
        self._record(end, float(np.linalg.norm(w[0])))

    # Steps per batch of data sums: bounds what a move of the lag line recomputes. Each batch is
    # twice the steps the last one ran, so after a move (the estimate is still moving) batches
    # are short, and the sums of steps that a move discards are little wasted work.
    _BATCH_STEPS = 50
    _MIN_BATCH_STEPS = 4

    def _run_steps(self, ends: np.ndarray) -> None:
        """Filter steps ending at ends[:-1]; ends[-1] is the look-ahead."""
        steps = ends[:-1]
        out_var, ang_var = self._noise.cumulative(self._outputs, self._angles, steps)
        q_v = self.nominal.g_mps2**2 * self._force_noise_var(out_var) * self._dt2(steps)
        r_v = self._velocity_noise(ang_var)
        done, batch = 0, self._BATCH_STEPS
        while done < len(steps):
            stop = min(done + batch, len(steps))
            ran = self._run_batch(ends, done, stop, q_v, r_v) - done
            batch = min(self._BATCH_STEPS, max(self._MIN_BATCH_STEPS, 2 * ran))
            done += ran
        self._levels = (out_var[-1], float(ang_var[-1]))
        self._anchor = int(steps[-1])

    def _dt2(self, steps: np.ndarray) -> np.ndarray:
        """Sum of dt^2 over each step's intervals (the noise of B1's integral), s^2."""
        a = self._anchor
        return np.add.reduceat(np.diff(self._t[a:steps[-1] + 1]) ** 2, np.concatenate([[0], steps[:-1] - a]))

    def _run_batch(self, ends: np.ndarray, first: int, stop: int, q_v: np.ndarray, r_v: np.ndarray) -> int:
        """Steps first..stop-1 on data sums along the current lag line; returns the next step
        to run (earlier than stop when the lag line moved to the estimate)."""
        a = int(ends[first - 1]) if first else self._anchor
        assert a is not None  # set by _start
        window = ends[first:stop + 1]                       # the steps and their look-ahead
        sums = step_sums(self._t[a:window[-1] + 1], self._angles_at_samples(a, window[-1] + 1),
                         self._outputs[a:window[-1] + 1], window - a, quadratic=self.options.nonlinearity)
        bounds = np.concatenate([[a], window])               # where the batch starts, then each step's end
        c0, w, lag_matrices = self._b2_inputs(bounds)
        lagged = LaggedSums(sums, 0.5 * (w[:-1] + w[1:]))   # at each step's mean platter rate
        batch = _Batch(first, bounds, sums, lagged, c0, w, lag_matrices, self._step_temperatures(bounds, stop - first))
        if self.filter.closed_loop:
            return self._closed_loop_steps(batch, stop - first, q_v, r_v)
        self._open_loop_steps(batch, stop - first, q_v, r_v)
        return stop

    def _step_temperatures(self, bounds: np.ndarray, m: int) -> np.ndarray | None:
        """The m steps' mean temperature less the reference."""
        if self._temp is None:
            return None
        assert self._temp_line is not None  # set by _start
        dtemp: np.ndarray = step_means(self._temp, bounds[:m + 1]) - self._temp_line.reference_C
        return dtemp

    def _log_temperatures(self, ends: np.ndarray, dtemp: np.ndarray | None) -> None:
        """Steps that ran into the temperature line (the budget's measured change)."""
        if dtemp is not None:
            assert self._temp_line is not None  # set by _start
            self._temp_line.add(self._t[ends], dtemp + self._temp_line.reference_C)

    def _thermal_columns(self, phi_full: np.ndarray, dtemp: np.ndarray | float) -> None:
        """k_T's columns of Phi: a bias at the step's temperature, so dW0's columns times its dT."""
        if self._thermal is not None:
            phi_full[..., self._thermal] = phi_full[..., SL_W0] * np.asarray(dtemp)[..., None, None]

    def _closed_loop_steps(self, batch: _Batch, m: int, q_v: np.ndarray, r_v: np.ndarray) -> int:
        """The live filter's steps: each at the estimate the step before left."""
        t = self._t
        g = self.nominal.g_mps2
        f = self.filter
        phi_full, h2_full = self._phi, self._h2
        for j in range(m):
            end, k = int(batch.ends[j + 1]), batch.first + j
            t_end = float(t[end])
            dtemp = 0.0 if batch.dtemp is None else float(batch.dtemp[j])
            x = self._projection(dtemp)
            offset, drift = float(f.p[-N_TIMING]), float(f.p[-1])
            t_mid = 0.5 * (float(t[batch.ends[j]]) + t_end)
            own = batch.lagged.shifted(j, self._lag.parts_from(offset, drift, t_mid))
            dv1, phi = b1_linearised(batch.sums, j, x, self.nominal, own)
            stretch = (1.0 - drift) ** 2                     # the module's seconds (timing.py)
            np.multiply(phi, stretch, out=phi_full[:, :self._n_model])
            self._thermal_columns(phi_full, dtemp)
            timing_columns(batch.lagged.lag_rate_ahead(j, x, g), t_mid, phi_full[:, -N_TIMING:])
            phi_full[:, -1] -= 2.0 * (1.0 - drift) * dv1
            self._v1 += stretch * dv1
            v2, h2_full[:, :self._n_model] = b2_linearised(batch.c0[j + 1], batch.w[j + 1], x)
            lag_rate = b2_lag_rate(batch.lag_matrices[j + 1], x)
            timing_columns(lag_rate, t_end, h2_full[:, -N_TIMING:])
            v2 = v2 + lag_rate * self._lag.parts_from(offset, drift, t_end)
            self._v1 -= f.step(phi_full, float(q_v[k]), self._v1 - v2, h2_full, float(r_v[k]))
            rate = float(np.linalg.norm(batch.w[j + 1]))
            self._count_innovation(rate)
            self._record(end, rate)
            self._log_temperatures(batch.ends[j + 1:j + 2], None if batch.dtemp is None else batch.dtemp[j:j + 1])
            offset, drift = float(f.p[-N_TIMING]), float(f.p[-1])
            if abs(self._lag.parts_from(offset, drift, t_end)) > REFRESH_S:
                self._lag = LagLine(offset, drift)
                return k + 1
        return batch.first + m

    def _open_loop_steps(self, batch: _Batch, m: int, q_v: np.ndarray, r_v: np.ndarray) -> None:
        """The refinement pass's steps. Its blocks stay at the reference and its lag line on the
        reference's (the estimate never moves them), so B1's increments and Phi, and B2's
        velocities and H2, are the same arrays step by step as the closed loop computes, for the
        whole batch at once; only the filter's predict and update go step by step."""
        x = self._projection()
        g = self.nominal.g_mps2
        drift = float(self.filter.p[-1])
        steps = np.arange(m)
        t_ends, t_starts = self._t[batch.ends[1:m + 1]], self._t[batch.ends[:m]]
        dv1, phi = b1_linearised(batch.sums, steps, x, self.nominal)
        stretch = (1.0 - drift) ** 2                         # the module's seconds (timing.py)
        phi_full = np.zeros((m, *self._phi.shape))
        phi_full[..., :self._n_model] = stretch * phi
        if batch.dtemp is not None:
            self._thermal_columns(phi_full, batch.dtemp)
        timing_columns(batch.lagged.lag_rate_ahead(steps, x, g), 0.5 * (t_starts + t_ends), phi_full[..., -N_TIMING:])
        phi_full[..., -1] -= 2.0 * (1.0 - drift) * dv1
        v1 = self._v1 + stretch * np.cumsum(dv1, axis=0)     # the open loop feeds nothing back into B1
        h2_full = np.zeros((m, *self._h2.shape))
        v2, h2_full[..., :self._n_model] = b2_linearised(batch.c0[1:m + 1], batch.w[1:m + 1], x)
        timing_columns(b2_lag_rate(batch.lag_matrices[1:m + 1], x), t_ends, h2_full[..., -N_TIMING:])
        z_v = v1 - v2
        rates = np.linalg.norm(batch.w[1:m + 1], axis=1)
        for j in range(m):
            k = batch.first + j
            self.filter.step(phi_full[j], float(q_v[k]), z_v[j], h2_full[j], float(r_v[k]))
            self._count_innovation(float(rates[j]))
            self._record(int(batch.ends[j + 1]), float(rates[j]))
        self._log_temperatures(batch.ends[1:m + 1], batch.dtemp)
        self._v1 = v1[-1]

    def _count_innovation(self, rate: float) -> None:
        """NIS of the last z_V update (3 expected), in regime II, where the timing shows."""
        if rate >= self.options.still_rate_deg_s * DEG:
            self._nis[0] += self.filter.innovation_nis
            self._nis[1] += 1

    def _record(self, end: int, rate: float) -> None:
        self._peak_rate = max(self._peak_rate, rate)
        regime = Regime.STILL if rate < self.options.still_rate_deg_s * DEG else Regime.OSCILLATION
        self.track.append(float(self._t[end]), regime, self._report_offset + self.filter.estimate * self._report_scale,
                          self.filter.sigma * self._sigma_scale)

    def _trim(self) -> None:
        """Drop samples no future step needs: keep a rate window and the difference stencils."""
        assert self._anchor is not None  # set by _start
        a = self._anchor
        keep_from = int(np.searchsorted(self._t, self._t[a] - self.options.rate_half_window_s - MAX_LAG_S)) - 1
        keep_from = max(0, min(keep_from, a - 3))
        if keep_from:
            self._t, self._angles, self._outputs = (x[keep_from:] for x in (self._t, self._angles, self._outputs))
            if self._temp is not None:
                self._temp = self._temp[keep_from:]
            self._anchor -= keep_from
            self._noise.shift(keep_from)

    # --- results ---------------------------------------------------------------
    def snapshot(self) -> DynamicSnapshot | None:
        if not len(self.track):
            return None
        return DynamicSnapshot(*self.track.last())

    @property
    def noise_levels(self) -> dict[str, object]:
        out_var, ang_var = self._levels
        return {"output_noise_mg": [float(x) for x in np.sqrt(out_var) / self.nominal.K * 1e3],
                "angle_noise_arcsec": float(np.sqrt(ang_var) / ARCSEC)}

    def residual_lag_s(self) -> float:
        """The lag's 1-sigma left after the estimation, the larger of the run's two ends (L = o - d t
        is linear in t, so its variance is largest at an end); options.assumed_delay_s without it."""
        if not self.options.estimate_timing:
            return self.options.assumed_delay_s
        assert self._t_first is not None  # a result needs a step
        cov = self.filter.covariance[-N_TIMING:, -N_TIMING:]
        ends = (np.array([1.0, -t]) for t in (self._t_first, float(self._t[-1])))
        return float(max(np.sqrt(e @ cov @ e) for e in ends))

    def showed_k_T(self) -> bool:
        """Whether the run's temperature changed enough to estimate k_T (thermal.observed)."""
        return self._thermal is not None and observed(self.filter.sigma[self._thermal],
                                                      self.filter.prior_sigma[self._thermal])

    def budget(self, duration_s: float) -> MethodicalBudget:
        p = self.filter.estimate
        temperature = None
        if self._temp_line is not None:
            assert self._thermal is not None  # a temperature line only with k_T states
            u_k_T_mg = float(np.max(self.filter.sigma[self._thermal])) * 1e3
            temperature = temperature_item(self._temp_line, self.showed_k_T(), u_k_T_mg, duration_s)
        return methodical_budget(duration_s, self._peak_rate, float(np.max(np.abs(p[SL_ANGLES]))),
                                 float(p[I_DLAMBDA2]) if self.separable else None, self.residual_lag_s(),
                                 temperature)

    def check_timing(self) -> None:
        """TimingError when the streams' timing is beyond what the filter pulls in."""
        if not self.options.estimate_timing:
            return
        offset, drift = self.filter.estimate[-N_TIMING:]
        nis = self._nis[0] / max(self._nis[1], 1) / 3.0
        if not (self.lag_clipped or nis > NIS_LIMIT or abs(drift) > DRIFT_LIMIT):
            return
        raise TimingError(f"the angle and output streams disagree in time beyond what the filter can pull in "
                          f"(offset estimate {offset * 1e3:.0f} ms, drift {drift * 1e6:.0f} ppm, innovations "
                          f"{nis:.0f}x their expected size; it follows +-{MAX_LAG_S * 1e3:.0f} ms and clocks within "
                          f"{DRIFT_LIMIT * 100:g} %): align the streams' time stamps or give the known offset "
                          f"(--angle-offset-ms), and stamp t_s with the module's own clock at its measured rate")

    def _stand_covariance(self) -> np.ndarray:
        """Covariance of (dpsi, dtheta_c, dlambda2) in arcmin^2: what a static run on this stand is corrected with."""
        stand = slice(I_DPSI, I_DLAMBDA2 + 1)
        scale = self._report_scale[stand]
        cov: np.ndarray = self.filter.covariance[stand, stand] * np.outer(scale, scale)
        return cov

    def require_oscillation(self) -> None:
        """CalibrationInputError unless the run reached regime II: a run too short for one filter
        step, or one whose platter never turned, is not a dynamic run (its result is the prior)."""
        if not len(self.track):
            raise CalibrationInputError(f"the run's {self._samples} samples are fewer than the dynamic filter's "
                                        f"warm-up ({self.options.warmup_s:g} s) and one rate window need: "
                                        "not a dynamic run")
        if self._peak_rate < self.options.still_rate_deg_s * DEG:  # no step in regime II (_record)
            raise CalibrationInputError(
                f"not a dynamic run: the platter never turned faster than {self.options.still_rate_deg_s:g} deg/s "
                f"(peak {self._peak_rate / DEG:.2g} deg/s); the dynamic method needs the oscillation of "
                "METHOD.md section 5 (a static run: use --method static or scalar)")

    def live_result(self) -> CalibrationResult:
        """The filter's current estimate as a result (no refinement)."""
        snap = self.snapshot()
        if snap is None:
            raise ValueError("no filter step yet: the run is shorter than the warm-up and one rate window")
        self.check_timing()
        notes = () if self.separable else (NOT_SEPARABLE_NOTE,)
        duration = float(self._t[-1] - self._t_first)
        extra = {"filter": {"steps": len(self.track), "step_hz": self._step_hz,
                            "loop": "closed" if self.filter.closed_loop else "open",
                            "peak_rate_deg_s": self._peak_rate / DEG, **self.noise_levels},
                 "budget": self.budget(duration).to_json(),
                 "stand_covariance_arcmin2": self._stand_covariance().tolist()}
        values, sigmas = dict(snap.values), dict(snap.sigma)
        if self._temp_line is not None:
            showed = self.showed_k_T()
            extra["thermal"] = summary(self._temp_line, showed)
            if not showed:   # a value the run did not show is null
                for name in THERMAL_NAMES:
                    values[name] = sigmas[name] = None
        sigma = parameter_set(sigmas)
        return CalibrationResult("dynamic", parameter_set(values), sigma, duration, self._samples, notes, extra,
                                 UncertaintyBudget.type_a_only(sigma.flat(), DYNAMIC_BUDGET_NOTE))

    def result(self) -> CalibrationResult:
        """The result of the data so far: with options.refine, the open-loop pass over all of it
        linearised at the live estimate (one Gauss-Newton step); the live result is in extra["live"]."""
        if self._recorded is None:
            return self.live_result()
        return self.refined_result(self._recorded)

    def refined_result(self, blocks: Iterable[AnySamples]) -> CalibrationResult:
        """The refinement pass over `blocks` of (t, angles, outputs), the data this filter saw again:
        fed block by block, as the live pass was (the filter's buffer, and so its cost, stays one
        rate window whatever the run's length)."""
        live = self.live_result()
        refined = DynamicCalibrator(self.meta, self.options, reference=self.filter.estimate,
                                    track=LatestStep(self.track.names), temperature=self._temp is not None,
                                    temperature_ref_C=None if self._temp_line is None else self._temp_line.reference_C)
        for chunk in _in_chunks(blocks):
            refined.update(*chunk)
        result = refined.live_result()
        extra = dict(result.extra, live={"values": live.flat(), "sigma": live.flat_sigma()},
                     refinement="open-loop filter pass linearised at the live result (one Gauss-Newton step)")
        return replace(result, extra=extra)


def calibrate_dynamic(run: RunData, options: DynamicOptions | None = None, *,
                      track_csv: str | Path | None = None) -> CalibrationResult:
    """The whole run at once (see DynamicCalibrator.result); track_csv: also write the live
    filter's estimate track there."""
    angles = run.angles_rad
    if angles is None:
        raise RunFileError("the run has no angle readings (lambda columns empty): the dynamic method needs them")
    return calibrate_dynamic_blocks(run.meta, lambda: [(run.t, angles, run.outputs, run.temp_C)], options,
                                    track_csv=track_csv)


def calibrate_dynamic_blocks(meta: RunMeta, blocks: Callable[[], Iterable[AnySamples]],
                             options: DynamicOptions | None = None, *,
                             track_csv: str | Path | None = None) -> CalibrationResult:
    """The same from `blocks()`, an iterable of (t, angles, outputs) called once a pass: a run read
    from its file block by block is never in memory whole, and neither is its track (streamed to
    track_csv, which appears whole once the result is computed)."""
    options = options or DynamicOptions()
    live_pass = _in_chunks(blocks())
    first = next(live_pass, None)
    temperature = first is not None and first[3] is not None   # the run reports temp_C
    names = parameter_names(options.nonlinearity, temperature)
    with contextlib.ExitStack() as files:
        track = (LatestStep(names) if track_csv is None
                 else TrackCsvWriter(files.enter_context(atomic_open(track_csv, newline="")), names))
        calibrator = DynamicCalibrator(meta, dataclasses.replace(options, refine=False), track=track,
                                       temperature=temperature)
        for chunk in itertools.chain([] if first is None else [first], live_pass):
            calibrator.update(*chunk)
        calibrator.require_oscillation()
        return calibrator.refined_result(blocks()) if options.refine else calibrator.result()


# Samples per update, 10 s at 1 kHz: the cost per sample does not depend on the run's length, and
# the temporaries of a step's sums stay about 40 MB (a 100k-sample block would take 150 MB).
BLOCK_SAMPLES = 10_000


def _in_chunks(blocks: Iterable[AnySamples]) -> Iterator[TemperatureSamples]:
    """The blocks in chunks of BLOCK_SAMPLES, each with its temp_C (None where the run has none)."""
    for t, angles, outputs, *rest in blocks:
        temp = rest[0] if rest else None
        for start in range(0, len(t), BLOCK_SAMPLES):
            stop = start + BLOCK_SAMPLES
            yield t[start:stop], angles[start:stop], outputs[start:stop], None if temp is None else temp[start:stop]
