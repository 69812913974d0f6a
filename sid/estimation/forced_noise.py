"""Cramér-Rao bounds that count the sensor noise on what the model reads from the record.

An output-error model integrates some states and reads the rest from the record, as SIDPAC's
nonlinear output error does: a lateral model reads ``V``, ``alpha``, ``q`` and ``theta``, and the
force coefficients it does not declare from the accelerometers (:class:`RecordModel`). The sensors'
noise on those channels is noise on the model's inputs (errors in variables): it moves the model's
outputs by ``J w``, with ``w`` the noise and ``J`` the model's response to it along the flight, and
the plain bound ``(S^T R^-1 S)^-1``, which sees the noise ``v`` on the fitted outputs only, is
optimistic (the Monte Carlo scatter of the table aircraft's ``Cn`` was 1.4-1.5 times that bound).

With the estimator's weighting ``W`` (the residual variances it fits, here ``R`` plus the mean
square of ``J w`` per output) the estimate's error is ``M_W^-1 S^T W (v - J w)`` to first order,
``M_W = S^T W S``, so its covariance is the sandwich::

    Cov = M_W^-1 [S^T W R W S + S^T W J Q J^T W S] M_W^-1

with ``Q`` the read channels' noise covariance. ``J`` is not formed: ``K`` antithetic pairs of noise
draws flown through the model in one batch give ``e_k = (y(w_k) - y(-w_k)) / 2 = J w_k`` (even
orders cancel), and ``S^T W J Q J^T W S`` is their mean ``(1/K) sum_k (S^T W e_k)(S^T W e_k)^T``:
the same noise a Monte Carlo of the estimate adds to every channel, probed through the model
instead of through the estimator.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sid.estimation.parameters import ParameterLayout
from sid.estimation.record_model import RecordModel
from sid.estimation.information import Information, scaled_inverse, undetermined
from sid.model.reference import Reference
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord

PROBES = 48
"""Antithetic pairs of noise draws: the extra term's relative sampling error is about ``sqrt(2/K)``,
20 % for 48 pairs, so a bound that the term doubles in variance carries about 5 %."""


def read_channels(spec: ModelSpec, record: FlightRecord, noise: Mapping[str, float]) -> tuple[str, ...]:
    """The record's noisy channels the model reads but does not fit: the states it does not integrate
    and the accelerometers (all but the fitted outputs and the integrated states, which only start it)."""
    skip = set(spec.outputs) | set(spec.states) | {"t"}
    return tuple(c for c in record.data if c not in skip and noise.get(c, 0.0) > 0.0)


def input_noise_responses(
    spec: ModelSpec,
    records: Sequence[FlightRecord],
    values: np.ndarray,
    noise: Mapping[str, float],
    *,
    probes: int = PROBES,
    seed: int = 0,
    reference: Reference | None = None,
) -> list[np.ndarray]:
    """Per record ``(probes, n, n_outputs)``: the model's output response ``J w_k`` to draws ``w_k`` of
    the sensors' noise (standard deviations ``noise``, SI) on the channels it reads (:func:`read_channels`).

    ``values`` is the estimate's full vector (aerodynamic parameters, initial states, biases in the
    layout of :class:`~sid.estimation.parameters.ParameterLayout`); the flights start from its initial states.
    ``reference`` is the point the fit's terms expanded about (default: the records' own).
    """
    rng = np.random.default_rng(seed)
    reference = spec.reference_for(records) if reference is None else reference
    models = [RecordModel(r, spec, reference=reference) for r in records]
    layout = ParameterLayout(spec, models)
    out = []
    for record, model, (theta, x0, _) in zip(records, models, layout.split(values)):
        channels = read_channels(spec, record, noise)
        if not channels:
            out.append(np.zeros((probes, record.n, len(spec.outputs))))
            continue
        draws = rng.standard_normal((probes, len(channels), record.n)) * np.array([noise[c] for c in channels])[:, None]
        flown = [RecordModel(record.with_channels(**{c: record[c] + sign * w[i] for i, c in enumerate(channels)}),
                             spec, reference=reference) for sign in (1.0, -1.0) for w in draws]
        forced = {s: np.stack([m.forced[s] for m in flown]) for s in model.forced}
        extra = {e: np.stack([m.extra[e] for m in flown]) for e in model.extra}
        batch = len(flown)
        y = model.fly(np.tile(theta[0], (batch, 1)), np.tile(x0[0], (batch, 1)), forced=forced, extra=extra).outputs
        out.append(0.5 * (y[:probes] - y[probes:]))
    return out


def errors_in_variables(
    sensitivities: Sequence[np.ndarray], R: np.ndarray, responses: Sequence[np.ndarray], names: Sequence[str]
) -> Information:
    """The information whose inverse is the sandwich covariance of the module docstring.

    ``sensitivities`` per record ``(n, n_out, P)``; ``R`` the fitted outputs' sensor-noise variances
    ``(n_out,)``; ``responses`` per record ``(K, n, n_out)`` from :func:`input_noise_responses`.
    """
    S = np.concatenate(sensitivities)
    e = np.concatenate(responses, axis=1)
    weight = 1.0 / (R + np.mean(e**2, axis=(0, 1)))
    M_w = np.einsum("kip,i,kiq->pq", S, weight, S)
    g = np.einsum("nki,i,kip->np", e, weight, S)  # (K, P)
    middle = np.einsum("kip,i,kiq->pq", S, weight**2 * R, S) + g.T @ g / e.shape[0]
    M_w_inv = scaled_inverse(M_w)
    covariance = M_w_inv @ middle @ M_w_inv
    return Information.from_covariance(covariance, names, undetermined(M_w))
