"""Input design as a convex problem: input power over harmonics, or weights over candidate signals.

Step 2 of the loop (:mod:`planner.loop`), after Mehra's and Morelli's frequency-domain
design: on the identification model linearised at trim (:mod:`planner.linear`) the Fisher
information of an input is linear in the power it puts at each frequency, so choosing the powers
that maximise ``log det M`` (D-optimal) or minimise relative variances under power and response
limits is a convex problem, solved here with cvxpy.

Information of a sinusoid (the constant of the multisine form). Let channel ``c`` carry
``u(t) = a cos(w t + phi)`` (rad) for a whole number of periods of a record of ``T`` s sampled every
``dt`` s (``N = T/dt`` samples), in periodic steady state. The output sensitivities are
``s(t) = Re(S a exp(j(w t + phi)))`` with ``S = dG_c(jw)/dtheta`` (``n_out x p``, from
:meth:`~planner.linear.PerturbedLinearisation.sensitivities`), and with ``R`` the per-sample noise
covariance (diagonal, the variances of :data:`sid.flight.sensors.DEFAULT_NOISE`)::

    M = sum_n s(t_n)^T R^-1 s(t_n) = (N a^2 / 2) Re(S^H R^-1 S)

since the terms in ``exp(2j w t)`` sum to zero over whole periods (for ``0 < w < pi/dt``). With
the power ``w_ck = a^2/2`` (rad^2, the mean square) of harmonic ``k`` on channel ``c``::

    M(w) = M_prior + sum_ck w_ck M_ck,    M_ck = (T / dt) Re(S_ck^H R^-1 S_ck).

(For unit amplitude instead of unit power and a continuous-time noise density ``R dt`` this is
the familiar ``(T/2) Re(S^H R^-1 S)``.) Orthogonal harmonics add their information, their powers and
their responses' powers, which is what makes the limits linear in ``w``:

- amplitude, by a design relative peak factor ``RPF`` (``peak = sqrt(2) RPF rms`` for a
  symmetric signal): ``sum_k w_ck <= (A_c / RPF)^2 / 2``. The alternative bound on the sum of
  amplitudes, ``sum_k sqrt(2 w_ck) <= A_c``, is not convex in the powers (a sum of concave
  functions bounded above), so it is not used;
- response excursion of output ``y`` (peak ``L_y`` with a response peak factor ``RPF_y``):
  ``sum_ck w_ck |G_yc(j w_k)|^2 <= (L_y / RPF_y)^2 / 2``.

The classical form weighs candidate pulses, doublets, multisteps and sines instead (then refines
the rounded schedule's amplitudes and places, :mod:`~planner.optimal.placement`); their information and
peak responses come from simulating the linearised sensitivities over the record
(:meth:`~planner.linear.PerturbedLinearisation.simulate`), not from Parseval's infinite-time form,
because the spiral (time constant of tens of seconds) does not die out within a record and wo

Modules: :mod:`~planner.optimal.problem` (the design problem and the information it predicts),
:mod:`~planner.optimal.allocation` (the convex program and the criteria), and the two forms,
:mod:`~planner.optimal.multisine` and :mod:`~planner.optimal.classical`; :mod:`~planner.optimal.overdrive`
scales a designed input up into its amplitude limits, clipped there, for more power.
"""
from planner.optimal.allocation import CRITERIA
from planner.optimal.classical import KIND_FACTORS, LAYOUTS, Candidate, ClassicalDesign, design_classical
from planner.optimal.multisine import ASSIGNMENTS, PEAK_FACTOR_ROUNDS, MultisineDesign, design_multisine
from planner.optimal.overdrive import GAINS, Overdriven, overdrive
from planner.optimal.problem import DesignProblem, multisine_information, record_information, record_peaks
from planner.optimal.floor import Floor, floor
from planner.optimal.reach import Reach, reach

__all__ = [
    "ASSIGNMENTS", "CRITERIA", "Floor", "GAINS", "Overdriven", "Reach", "floor", "overdrive", "reach", "KIND_FACTORS", "LAYOUTS", "PEAK_FACTOR_ROUNDS", "Candidate", "ClassicalDesign", "DesignProblem",
    "MultisineDesign", "design_classical", "design_multisine", "multisine_information", "record_information",
    "record_peaks",
]
