"""Inputs a flight-test engineer designs with, as plain parametric objects (depends on nothing else of ours).

- :mod:`maneuvers.signals`: steps, pulses, doublets, multisteps, sine pulses, sines, sweeps,
  multisines and tabulated inputs, each with ``sample``, ``duration`` and ``energy_spectrum``;
- :mod:`maneuvers.multisine`: harmonics in a band, orthogonal channels, relative peak factor,
  Schroeder and optimised phases;
- :mod:`maneuvers.schedule`: a :class:`Maneuver` of signals on ``de``, ``da``, ``dr`` with limits,
  TOML files, CSV inputs and sampling;
- :mod:`maneuvers.summary`: per-channel figures (peak, RMS, peak factor, rate, energy band) and
  each signal in words a pilot can fly;
- :mod:`maneuvers.spectrum`: the Fourier transforms behind the energy spectra.

Units are SI and radians: amplitudes in rad (deviations from trim), times in s, frequencies in Hz
(rad/s where a name ends in ``_rad_s`` or is ``omega``).
"""
from maneuvers.errors import ManeuverError
from maneuvers.multisine import (
    band_harmonics,
    design_multisines,
    dyadic,
    interleave,
    optimise_phases,
    rpf,
    schroeder_phases,
    start_at_zero,
)
from maneuvers.schedule import CHANNELS, Maneuver, ManeuverSamples, Segment, load_maneuver
from maneuvers.signals import (
    SIGNAL_KINDS,
    Doublet,
    HalfSinePulse,
    Multisine,
    Multistep,
    Pulse,
    Signal,
    Sine,
    SineDoublet,
    Step,
    Sweep,
    Tabulated,
    signal_from_dict,
)
from maneuvers.spectrum import energy_band
from maneuvers.summary import ChannelSummary, describe_signal, summarise

__all__ = [
    "CHANNELS", "SIGNAL_KINDS", "ChannelSummary", "Doublet", "HalfSinePulse", "Maneuver", "ManeuverError",
    "ManeuverSamples", "Multisine", "Multistep", "Pulse", "Segment", "Signal", "Sine", "SineDoublet", "Step",
    "Sweep", "Tabulated", "band_harmonics", "describe_signal", "design_multisines", "dyadic", "energy_band",
    "interleave", "load_maneuver", "optimise_phases", "rpf", "schroeder_phases", "signal_from_dict",
    "start_at_zero", "summarise",
]
