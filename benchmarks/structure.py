"""Model-structure determination on two families: a third-party truth (JSBSim's F-16) and randomised known truths.

The rules measured (:data:`RULES`): :func:`sid.structure.stepwise.stepwise` at 95 % confidence, the
constant forced: the F-in/F-out procedure run to its end with the Sidak thresholds (the default),
the same with Eq. (1)'s hierarchy (``hierarchy=True``: a derivative's significant lower-order
parents, ``da`` for ``alpha^2*da``, enter before it), the same refined by swaps (``exchange=True``:
a selected term replaced by a candidate while that lowers the residual, :mod:`sid.structure.exchange`),
Hall, Gupta and Tyler's total-F maximum with the Sidak F-in (the old default) and with its own per-test F-in,
and the minimum predicted square error with sigma_max^2 the pool's residual variance or Klein &
Morelli's variance of y. STLSQ (PySINDy, sequentially thresholded least squares, threshold by 5-fold
cross-validation) joins the randomised family when PySINDy is installed.

**Third-party family** (:mod:`benchmarks.structure_f16`). Twelve records flown on ``jsbsim:f16`` at 4572 m with its pitch hold at
1.0 rad/s (:data:`F16_PITCH_HOLD_WN`, which keeps the elevator in its table cell): at trims of 7.5, 12.5, 17.5, 22.5 and 27.5 deg alpha, the
middles of the tables' 5 deg cells (at a breakpoint the slopes on either side differ, by 30 to 170 %
for Cm_alpha at 5, 15, 20 and 30 deg, and no local derivative describes the truth), a lateral record
(aileron and rudder doublets, 24 s: the maneuver flown twice, the second time mirrored,
:data:`benchmarks.structure_f16.REPEATS`) and a longitudinal one (four elevator 3-2-1-1s, every other
one mirrored, in 20 s: :data:`benchmarks.structure_f16.LONGITUDINAL_REPEATS`), each flown three
times as separate records from the trim and fitted together (:data:`benchmarks.structure_f16.RECORDS`,
paragraph "Separate records" below), each input sized as a
flight-test card asks of a small-perturbation maneuver (:data:`LOCAL_PEAKS`: 2 deg alpha, 20 deg/s
roll rate, 2 deg sideslip, within the surface's travel); and two alpha sweeps (a slow elevator ramp
out and back, sized to carry alpha from 5 to 20 deg and from 20 to 8 deg, with elevator 3-2-1-1s and
aileron and rudder doublets at four alphas each, never two surfaces' pulses together:
:data:`SWEEP_DE_S`). The sensors add their default noise (0.1 deg on the angles, 0.1 deg/s on the
rates, 0.05 m/s^2 on the accelerometers: typical of flight-test instrumentation). Each coefficient
is offered the pool of Hall, Gupta and Tyler's Eq. (1) to cubic order in alpha and beta, times one
rate or control at most, those of its own axis (their Table 1, :data:`sid.model.candidates.TABLE_1`), over the variables
the record moves (:func:`offered`, and sidplan's excitation guard on the measured record), up to 49
terms.

A term is dominant when its contribution along the noise-free record is at least 5 % of the RMS
variation of JSBSim's own coefficient there, in the truth's flight fit: the forward path, stopped at
R^2 = 0.999, on JSBSim's coefficients evaluated where the record's variables move independently
(:func:`truth_design`: the record's own values of each variable, shuffled one by one). A fit to the
flight itself would split the truth among whatever the flight made collinear (the pitch hold ties
``de`` to ``alpha`` and ``q``), and call offsetting twins dominant. A term's contribution along the
record is the part of its share of the fit that the fit's other terms cannot stand in for there
(:func:`dominant_terms` says why: measured by its share alone, terms the decorrelated fit needs
apart cancelled along the flight, one of CX's at 195 % of the coefficient's variation at 22.5 deg, and 42 of the 182
terms so counted were shares the flight does not contain). A dominant term collinear with
the record's other dominant ones (variance inflation above 10 in the noise-free record) is marked:
no rule can be expected to separate it from them.

Printed: per record and coefficient, how many terms the default rule, the default rule on smoothed
states and the old default kept, and which dominant ones each missed; then per rule the dominant
terms found, the coefficients with all found, the local records' derivatives within 15 % of the
truth-derivative probe (:mod:`sid.truth.probe`; the fitted model's derivative at the probe's trim,
not its linear coefficient, which is the slope at the record's mean), and the CPU time per
coefficient (process time: the machine is shared, and wall time would measure the other jobs too).
Then why each dominant term was missed, in the record's own figures (:func:`evidence`): its
contribution, its partial F with the truth's dominant terms alone on the measured record against
the rule's F-in, its variance inflation, the noise-free least-squares error on those terms, and the
coefficients whose truth the pool cannot represent (the truth's fit short of R^2 0.99); then the
local estimates off by more than 15 %, each classified (below), the compared derivatives at which
the probe's one-sided differences disagree, and how many of the missed dominant terms are
collinear or mostly noise.

**Which local estimate.** The "local within 15 %" column of each rule is the regression's: the
least-squares estimates of the structure step (equation error), on the measured states. Those carry
the errors-in-the-variables bias of noisy regressors: ``CZ: de`` was 24 % off the probe at 7.5 and
12.5 deg (15 % at 27.5 deg) where least squares on noise-free regressors with the same measured
coefficient is 2 %: the pitch hold ties ``de`` to the noisy ``alpha`` and ``q``. What ``sidplan
identify`` gives the user is not that estimate but maximum likelihood started from it, which
integrates the states from the measured controls and has no regressor noise to suffer. The row
"then output error (identify)" is that final estimate, :func:`sid.identification.identify` on each
local record with the default rule's terms as the model (:func:`benchmarks.structure_f16.chain_estimate`,
standard errors the coloured-residual bounds ``identify`` reports); the list of estimates off by more
than 15 % prints both. The probe and the 15 % target are the same for both columns. Figures
(output error / filter error, ``--f16-method filter-error``, about 25 minutes of CPU with the
completed-structure fits below): 88 / 92 of the 98 local estimates within 15 % against the
regression's 87, ``CZ: de`` 0-3 % / 0-3 %, ``CY: da`` at 7.5 deg 83 % / 28 % (filter error: 4.3
bounds, 24 % with the completed structure; its process noise takes part of the yaw equation's
error, and what is left was not diagnosed over draws).

**CY: da at 7.5 deg.** Output error puts it 83 % off the probe (4.5 of its coloured bounds, 12.8 of
its plain ones) though the same fit on the noise-free record is 1 % off. Diagnosed by
``benchmarks/f16_lateral_bias.py`` (its docstring has the figures): not the lateral equations (fed
JSBSim's own coefficients along the flight, sid's give JSBSim's roll and yaw accelerations and side
force to 1e-15 on this flight; ``tests/sid/test_truth_jsbsim.py`` holds them within 1e-4 of each
range on its own Mach 0.6 flight, where they agree to 6e-5, a difference not traced), not the weight of ``ay``'s noise (the fitted residuals are the
sensors' noise, 0.054 against 0.05 m/s^2) and not the draw (over six fresh draws 59 % off on average,
spread 8 %): the structure. The rule leaves Cn's ``phat`` out (partial F 4.9 against F-in 8.6 in the
regression, 1.6 % of Cn's variation: not dominant), and output error, which integrates the coupled
states, offsets the yaw equation's missing term with CY's ``da`` and ``rhat``. With ``Cn: phat``
added ``CY: da`` is 2 % off on average over the draws, spread 8 %, as its bound (7 %) says. The
noise-free fit is near the probe because it weighs ``beta`` by its tiny residual and hardly sees the
yaw equation's error.

**Re-test** (``--f16-retest``, added with issue 12's re-test: printing only, no figure of the table
moves). ``identify --retest`` (:func:`sid.diagnosis.retest.retest`, at its 99 % confidence) on each
local record, the rule's left-out candidates offered as the model's candidates: the left-out terms
tested against the output-error fit and entered one a round while significant. Measured: 91 of the
98 local estimates within 15 % (output error alone 88), 4 terms entered, all on lateral records (at
7.5 deg ``Cl: beta*phat``, ``Cn: phat``, ``Cn: beta*da``: ``CY: da`` 83 % -> 23 % off, 4.5 -> 3.6
bounds, ``CY: rhat`` 37 % -> 4 %; at 27.5 deg ``Cl: beta*dr``); no estimate within 15 % moves out.
At 95 %: 93 of 98, 7 terms (``CY: rhat`` at 17.5 deg among them: ``CY: phat`` 18 % -> 1 %).

**Classified misses.** Each local estimate off by more than 15 % is printed with the probe's
derivative, the estimate, its error and bound relative to the probe, the error in bounds, the same
estimator's with the completed structure (the default rule's terms and the probe's linear terms it
left out, :func:`benchmarks.structure_f16.completed`), the regression's mean and spread over fresh
noise draws, and its class (:func:`benchmarks.structure_f16_print.classify`): information-limited
(within 3 bounds, and for the regression a mean over draws within 15 %), structure (not, but the
completed structure halves the error, or without draws brings it within 3 bounds) or bias (neither:
what the pool or the equations cannot represent, or the regressors' noise). Measured: of the
regression's 11 misses 7 information and 4 bias (``CZ: de`` at 12.5 deg, 3.1 bounds and a mean of
15 % over draws: the regressors' noise, least squares on noise-free regressors with the measured
coefficient is 2 % off; ``CX: qhat`` at 12.5 and 17.5 deg and ``CX: de`` at 27.5 deg, means over
draws 23-44 %: CX's kinks, below); of output error's 10, 8 information, 1 structure (``CY: da`` at
7.5 deg, above) and 1 bias (``CX: de`` at 27.5 deg); of filter error's 6, 4 information and 2 bias
(``CY: da`` at 7.5 deg, ``CX: de`` at 27.5 deg). The information-limited ones are CY's ``da``,
``phat``, ``rhat`` and ``dr`` (bounds of 8-35 % of the probe's value: the side force of a small
maneuver is near the accelerometers' noise), ``CX: qhat`` at 7.5 deg (bound 23 %), ``CZ: de`` at
7.5 and 27.5 deg (the regression's, with the regressors' noise: 11 and 6 % over draws) and
``Cn: rhat`` at 27.5 deg (output error, 2.2 bounds). Changed with issue 12's follow-up, printing only (no figure of the table
moves): the completed-structure fits, the classification, and for the missed dominant terms the
rule's selection on the noise-free record and over the noise draws, so that each miss carries the
evidence of its cause.

**Noise draws.** Each estimate off by more than 15 % is also shown over :data:`NOISE_DRAWS
<benchmarks.structure_f16.NOISE_DRAWS>` fresh draws of the sensors' noise on the same noise-free
flight, the structure held (:func:`benchmarks.structure_f16.noise_draws`): the mean estimate's error
(the method's bias on this record) and the spread (the draw's). CY's ``da``, ``phat`` and ``dr`` at
7.5, 17.5 and 27.5 deg have means 1-12 % off with spreads of 7-16 %: the records' noise, not a bias
(the records are kept: flown twice, mirrored, as :data:`benchmarks.structure_f16.REPEATS` says).
``CZ: de``'s mean is 11-15 % off (the regressors' noise, gone in the output-error column), ``CX:
qhat``'s at 17.5 deg and ``CX: de``'s at 27.5 deg 44 % (the tables' kinks, below).

**CX's missed terms.** The five dominant terms the default rule misses are CX's at 17.5, 22.5 and 27.5
deg, where the pitch hold swings the elevator across the breakpoints of CX's table in ``de`` (0 and
-10 deg: at 22.5 deg it moves from -12.6 to 3.4 deg). Per miss the list prints the whole pool's
least squares on the noise-free record (:func:`benchmarks.structure_f16.representation`): R^2 0.986,
0.889 and 0.912 of JSBSim's own CX, and the missed term's coefficient 13-69 % off the truth's fit
with no noise at all. That was read as a pool limit no rule can pass; checked, it is only half of
it. On the noise-free record the default rule keeps all five (among the 8 to 11 terms it keeps
there), and over 20 fresh noise draws it keeps them in 20, 10, 60, 55 and 30 % of the draws
(``alpha^2`` at 17.5, ``alpha^2`` and ``de`` at 22.5, ``alpha^2`` and ``qhat`` at 27.5 deg). With the
truth's own terms their partial F on the measured record is 11.0, 0.4, 7.6, 8.6 and 5.4 against
F-ins of 7.5 to 7.9: three below. So the misses are the sensors' noise against small effects (the
information the records carry), on coefficients where the pool is a poor representation of the
truth (the truth's fit R^2 0.81 to 0.96), so that what a "dominant" term stands for is itself the
pool's approximation of CX's table kinks, and its value along the record (13-69 % off without
noise) not a derivative of the truth. Powers
of the control (``de^2``, ``de^3``, ``alpha*de^2``: within the term grammar, beyond Eq. (1)'s one
control per term) let the pool follow the kinks (the truth's fit R^2 0.96, 0.81, 0.83 -> 0.997,
0.971, 0.972), but they add dominant terms the records show even less: the default rule then finds
1 of 4, 1 of 5 and 3 of 6 of them instead of 2 of 3, 1 of 3 and 2 of 4. They are printed as that
measurement (:func:`benchmarks.structure_f16.control_powers`), not offered in the pool.

**Pitch hold at 1.0 rad/s** (issue 12's miss list; every paragraph above gives figures flown at 1.5
rad/s). At 1.5 rad/s the hold swung the elevator across its table's break at zero (above); at 1.0
rad/s it stays on its side (:data:`benchmarks.structure_f16.F16_PITCH_HOLD_WN` gives the
excursions), alpha's peaks still 2 deg. Measured (``--no-stlsq --f16-retest --cases 0``): the pool
now represents every coefficient (no truth's fit short of R^2 0.99), and least squares on the
probe's terms on the noise-free records is within 15 % in 101 of 101 (worst 9 %; it was 93 of 100,
worst 110 %): the records measure the probe's derivatives. Dominant terms found 142 of 149 (all of
them in 39 of 42 coefficients; at 1.5 rad/s 140 of 145); local estimates within 15 %: regression 86
of 97, output error 88 of 97, with the re-test 89 of 97 (4 terms entered; at 1.5 rad/s 87, 88 and
91 of 98). The seven misses are CX's at 17.5 deg (``de``), 22.5 deg (``alpha``, ``alpha*de``,
``alpha^2``, ``de``) and 27.5 deg (``alpha^2``, ``qhat``): the default rule keeps each on the
noise-free record, and with the truth's own terms their partial F on the measured record is 0.0-5.5
against F-ins of 7.5-7.9, so it is the record's information that misses them, not the rule. Tried
and taken back: counting the first-order candidates apart from the higher-order ones in Sidak's
count found 144 of 149 and 93 of 99 here, but lowered both bars, and on the table aircraft the
design loop then kept terms with bounds of 230 % and flew worse designs than the baseline.

**Longitudinal repeats** (``--f16-longitudinal-repeats``, ``--f16-longitudinal-s``; added with
issue 12's last miss list, whose seven misses, above, were the records' information): the
longitudinal 3-2-1-1 is flown four times in its 20 s (:data:`benchmarks.structure_f16.LONGITUDINAL_REPEATS`
says how and why), the same on every record, no longer twice. Measured (``--no-stlsq --f16-retest
--cases 0``), flown twice in 20 s (before) / three times in 20 s / four times in 20 s (now) / three
times in 30 s / four times in 40 s (without the re-test, whose fits there take minutes each):

- dominant terms found 142 / 142 / 145 / 145 / 146 of 149, 149, 149, 150, 150 (all of them in 39 /
  39 / 40 / 39 / 40 of 42 coefficients);
- the regression's local estimates within 15 % 86 of 97 / 88 of 97 / 93 of 99 / 88 of 98 / 90 of 99;
- output error's (``identify``) 88 of 97 / 90 of 97 / 92 of 99 / 72 of 81 / 78 of 90, with the
  re-test 89 of 97 / 91 of 97 / 93 of 99 / 73 of 81 / not measured;
- least squares on the probe's terms on the noise-free records 101 of 101 (worst 9 %) / 98 of 101
  (20 %) / 101 of 101 (9 %) / 100 of 102 (26 %) / 102 of 102 (9 %);
- CPU 3.6 / 2.6 / 3.4 / 3.6 / 3.6 ms median per coefficient, 13.2 / 13.2 / 7.8 / 11.8 / 13.2 ms at most
  (each run's own, on a shared machine; four in 20 s run again as the default gave 3.2 and 12.0 ms,
  and 2.8 and 12.0 ms in the paragraph "Separate records" below, every other figure the same: the
  machine's load, not the selection).

The randomised family is not flown: its F1 stays 0.996 (default rule, 200 cases, seed 0).

Four in 20 s is better than twice in every column (the noise-free check equal), and better than the longer records in all but
one dominant term. The longer records fail output error on the statically unstable trims (12.5 and
27.5 deg): three times over 30 s, the regression's start values depart on both records (``identify``:
"the model diverges ... already at the start values"); four times over 40 s, on the 27.5 deg record,
and on the 12.5 deg one the fit stops at its 40 iterations unconverged, 170 to 216 s of CPU a fit
(154 s since output error restarts Newton from its own flight), its bounds
not finite and five of its estimates 19-106 % off the probe. Three in 20 s leaves the 3-2-1-1s'
mirroring odd (two of one sign, one of the other), and its noise-free check falls to 98 of 101.

What four in 20 s does not close: four dominant terms, all CX's, are still missed (``alpha*de`` and
``de`` at 22.5 deg, partial F with the truth's own terms 2.1 and 1.1 against an F-in of 7.5, kept in
10 and 5 % of 20 fresh noise draws; ``alpha^2`` and ``qhat`` at 27.5 deg, 1.3 and 7.8 against 7.5,
kept in 15 and 50 %), each kept by the rule on the noise-free record: the information still, but for
``qhat`` at 27.5 deg, which the record shows at F 7.8 and this draw's selection does not keep. Local
estimates off by more than 15 %: the regression's 6, all classed information-limited (CY's ``da``,
``phat`` and ``dr`` on the lateral records and ``CX: qhat`` at 7.5 and 22.5 deg, 22 % each, 0.9
bounds); output error's 7, six information-limited (``CX: qhat`` at 12.5 deg 27 %, 1.4 bounds, and
at 22.5 deg among them) and ``CY: da`` at 7.5 deg (structure, above). The lateral doublets flown four
times in their 24 s (``--f16-lateral-repeats 4 --f16-lateral-s 24``, the pulses' starts halved,
beside the longitudinal default) were measured too and not adopted: local estimates within 15 % go
to 94 of 98 (regression), 95 of 98 (output error, ``CY: da`` at 7.5 deg back within 15 %) and 95 of
99 (re-test), and the noise-free check to 102 of 102, but dominant terms found fall to 144 of 150:
at 12.5 deg the rule drops CY's ``da`` and ``phat`` (partial F 164 and 74 against 8.5, kept in 85
and 75 % of fresh noise draws and by the hierarchy rule: this draw's), and the sideslip's RMS at
27.5 deg falls from 1.39 to 0.50 deg (the overlapping responses reach the card's peaks with smaller
inputs), so it trades the first target for the second.

**Separate records** (``--f16-records N``, :data:`benchmarks.structure_f16.RECORDS`; added with
issue 12's remaining misses, the records' information still): each local record flown ``N`` times
as separate records from its trim, the same inputs (so the same noise-free flight), each with its
own draw of the sensors' noise, and the chain run on them together as ``sidplan identify`` fits
several records (the structure step regresses them stacked; output error and the re-test fit them
jointly, each record its own initial state). A longer record would carry the information too, but
output error integrates it open loop and diverges on the unstable trims (above); each separate
record starts from its trim. The sweeps are flown once. The dominant terms and the probe are the
one record's: the repeats' noise-free flights are one flight, so the dominance test on their twins
stacked is the test on the first; so are the noise-free checks (the rule and least squares on the
noise-free record), where copies of the same rows would only inflate the F statistics. Measured
(``--no-stlsq --f16-retest --cases 0``), N = 1 (before) / 2 / 3 (now) / 4:

- dominant terms found 145 / 146 / 147 / 147 of 149 (all of them in 40 / 40 / 41 / 41 of 42 coefficients);
- the regression's local estimates within 15 % 93 / 95 / 97 / 98 of 99; output error's 92 / 96 / 98 /
  97 of 99; with the re-test 93 / 96 / 97 / 97 of 99 (terms entered 4 / 1 / 7 / 8);
- least squares on the probe's terms on the measured records 95 / 94 / 98 / 97 of 101; on the noise-free
  record 101 of 101 (worst 9 %) throughout, as it must;
- CPU 2.8 / 3.8 / 5.6 / 5.8 ms median per coefficient, 12.0 / 11.7 / 11.0 / 10.6 ms at most; the run
  about 4 / 5 / 6 / 8.5 minutes on the shared machine.

Every column gains from one record to three; four gains one of the regression's estimates and
loses one of output error's (``CX: qhat`` at 12.5 deg, 16 %, 1.7 bounds: information) at half as
much time again, so the default flies three (before: one; the paragraphs above give one record's figures). What three
leave: two dominant terms, CX's ``alpha`` and ``de`` at 22.5 deg (partial F with the truth's own
terms 0.8 and 1.9 against an F-in of 7.4, kept by the rule on the noise-free record and in 80 and
25 % of fresh noise draws). ``de``'s partial F there is 1.1 / 3.1 / 1.9 / 5.5 from one record to
four (kept in 5 / 10 / 25 / 40 % of the draws): about 1.1 a record, as the information alone
would give, and so at the F-in near seven records (extrapolated from this draw; flown, and over
fresh draws, in the paragraph "More records" below). ``alpha`` was found
with one and two records; with three and four its partial F is 0.8 and 1.4 (variance inflation 8.8
among the dominant terms, least squares on them 18 % off without noise: the record hardly tells it
from them) and the rule keeps it in 80 and 75 % of the draws: this draw's. Local estimates off by more than 15 %: the
regression's ``CX: qhat`` at 7.5 deg (25 %, 1.8 bounds; over fresh draws a mean 11 % off, spread 14
%: information) and ``CZ: de`` at 27.5 deg (16 %, 3.1 bounds: the regressors' noise, as above;
output error 5 %); output error's ``CX: qhat`` at 7.5 deg (19 %, 1.4 bounds: information); the
re-test's that one and ``CY: phat`` at 22.5 deg (14.2 -> 15.0 %, 2.0 bounds, after ``Cl: beta*dr``
entered: the one estimate the re-test moves out of 15 %). ``CY: da`` at 7.5 deg, output error's
structure miss of one record (80 %, ``Cn: phat`` left out), is 16 % off with two records (``Cn:
phat`` kept; 3.2 bounds) and within 15 % with three.

**Lateral repeats** (moved from :data:`benchmarks.structure_f16.REPEATS`). The lateral maneuvers flown four times (48 s, ``benchmarks/structure.py
--f16-lateral-repeats 4``), the regression's local estimates within 15 % go from 87 to 90 of 98 and
the output error's from 88 to 92 (CY's misses from four to one, ``phat`` at 17.5 deg, 19 % with a
spread of 13 % over noise draws), but the 7.5 deg record's ``CY: da`` then has a mean 16 % off the
probe over noise draws with a spread of 3 % (flown twice: 1 % and 7 %), a bias the longer record
brings with it: its structure's, not the record's. With the probe's linear terms the rule left out
added to each coefficient (the completed structure of :func:`benchmarks.structure_f16.completed`; at 7.5 deg on the twice-flown
record the term that matters is Cn's ``phat``, ``benchmarks/f16_lateral_bias.py``) it is 7 % off, and output error's 21 %
becomes 6 % (re-measured with the option: regression 90 and output error 92 of 98 within 15 %). The lateral records stay flown twice, the benchmark's figures comparable
with those before; the four-times figures are the option's, and those of four times in the same
24 s (``--f16-lateral-s 24``) are in the paragraph "Longitudinal repeats" above.

**More records** (issue 12's follow-up: what flight-test practice closes the two dominant misses
of three records, CX's ``alpha`` and ``de`` at 22.5 deg, and the 15 % misses). Measured
(``--no-stlsq --f16-retest --cases 0``), ``--f16-records`` 3 (the default) / 5 / 7:

- dominant terms found 147 / 148 / 148 of 149 (all of them in 41 of 42 coefficients throughout);
  missed: CX's ``alpha`` and ``de`` at 22.5 deg / ``alpha`` / ``alpha`` (``alpha`` kept in 80 / 80 /
  70 % of 20 fresh noise draws, partial F 0.8 / 0.6 / 1.8 against F-ins of 7.2-7.4; ``de`` with
  three records in 25 %, partial F 1.9);
- local estimates within 15 %: the regression's 97 of 99 / 97 of 100 / 99 of 100, output error's
  98 of 99 / 99 of 100 / 100 of 100, with the re-test 97 of 99 / 99 of 100 / 100 of 100 (terms
  entered 7 / 7 / 9); the estimate count grows by ``CX: de`` at 22.5 deg, found from five records
  on and 18 % off there (bound 28 %: information);
- misses: ``CX: qhat`` at 7.5 deg (the regression's 25 / 22 / 18 %, 1.8 / 2.0 / 1.9 bounds; output
  error's 19 % / within / within), ``CZ: de`` at 27.5 deg (the regression's 16 % / within / within),
  ``CX: qhat`` at 27.5 deg (the regression's, with five records: 16 %, 0.9 bounds), ``CX: de`` at
  22.5 deg (five records, 18 %, both estimators), ``CY: phat`` at 22.5 deg (the re-test's, three);
- least squares on the probe's terms on the measured records 98 / 98 / 100 of 101;
- CPU 4.2 / 6.6 / 7.4 ms median per coefficient, 10.0 / 12.0 / 22.6 ms at most; the run about 6 /
  11 / 16 minutes on the shared machine.

Seven records leave one 15 % miss, the regression's ``CX: qhat`` at 7.5 deg (18 %, 1.9 bounds:
information; output error's 11 %), but no number of records closes ``CX: alpha`` at 22.5 deg: over 40 fresh draws
(``benchmarks/structure_f16_draws.py``, whose docstring has the figures) the rule keeps all five of
CX's dominant terms there in none at one, three, five or seven records, ``alpha`` and ``alpha*de``
standing in for each other (the pitch hold ties ``de`` to ``alpha``), while ``de``'s median
partial F grows as the information (2.3 / 6.9 / 12.6 / 17.9 from one record to seven: about 2.4
a record, not the 1.1 that one draw per record suggested above, and kept in 5 / 22 / 55 / 62 %). So the
benchmark's 148 is one draw's, as its 147 is, and no setting of records closes every miss: the
default stays three. A larger elevator input keeps the elevator on its side of zero at 22.5 deg only
(the draws module's paragraph), and the accelerometers' noise is realistic: the benchmark's 0.05 m/s^2
at 50 Hz (a density of 0.010 m/s^2 per root hertz) is about twice the HFB-320 flight record's own
``ax`` noise (0.010 m/s^2 at 10 Hz by second differences, 0.0046 per root hertz; the record
:mod:`benchmarks.hfb320` reads),
and at 22.5 deg the longitudinal maneuver moves ``ax`` by 0.019 m/s^2 RMS, below one sample's noise:
CX there is a small force measured over many samples.

**Exchange.** The default rule keeps a stand-in that entered first (issue 12: at 27.5 deg, over 40
fresh draws of three records, CX misses ``alpha^2`` in 24, with ``alpha^2*de`` in its place in 22);
``exchange=True`` swaps it out when the swap lowers the residual (:mod:`sid.structure.exchange`).
Measured with three records (the rules table, ``--no-stlsq --cases 0``): 147 of 149 dominant terms,
all in 41 of 42 coefficients, 97 of 99 local within 15 %, the default's counts (the table lists the
default's misses only), CPU 5.3 ms median and 16.0 ms at most per coefficient (default 5.1 and 10.2,
same run). Over 40 fresh draws (``benchmarks/structure_f16_draws.py --rule``) it keeps CX's
``alpha^2`` at 27.5 deg in 20 / 72 / 90 / 92 % at 1 / 3 / 5 / 7 records (default 12 / 40 / 60 / 78
%) and leaves 22.5 deg where it was (all five in no draw). Randomised family: F1 0.995 (default
0.996), 4.97 ms a selection (4.75). Not the default: that choice is the issue's (the figures are the
default's beside it).

**Randomised family.** Each case builds a candidate pool of polynomial terms (up to degree 3) in a
few flight-like signals (sums of low-frequency sines, mixed so that they are correlated, around a
non-zero operating point), draws a sparse truth among the candidates, adds white noise at a given
signal-to-noise ratio, and asks each rule which terms are in the model. Case parameters, drawn per
case: 20-60 candidates, 2-10 true terms, SNR 5-50 (std of the noise-free output over std of the
noise, log-uniform), 100-2000 samples (log-uniform) over 10-40 s. Each true term's coefficient is
``±U(0.5, 2) / std(x_j)``: every true term moves the output by 0.5 to 2 of its own standard
deviations' worth, so all are meant to be found. With ``--weak`` the factor is log-uniform in
0.05-2 instead: some true effects are then smaller than the noise. Printed: precision, recall and
F1 of the selected terms (the constant not counted), pooled over the cases of each SNR band and
overall, the fraction of cases recovered exactly, and the CPU time per selection. Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/structure.py [--cases 200 (0: the F-16 alone)] [--seed 0] [--weak] [--no-f16] [--no-stlsq] [--f16-lateral-repeats 2] [--f16-lateral-s 24] [--f16-longitudinal-repeats 4] [--f16-longitudinal-s 20] [--f16-records 3] [--f16-method output-error] [--f16-retest]

The F-16 family alone (``--no-stlsq --cases 0``), its local records flown three times each, takes about
six minutes of CPU on the shared machine; STLSQ's cross-validation over the randomised family takes most
of the rest (``--no-stlsq`` leaves it out). The F-16's records are flown afresh, their inputs sized by
flying them first (about 20 s).
"""
from __future__ import annotations

import argparse
import itertools
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# Measure the sid of this checkout, not whichever one an editable install elsewhere points at.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sid.structure.stepwise import stepwise  # noqa: E402
from benchmarks.structure_f16 import LONGITUDINAL_RECORD_S, LONGITUDINAL_REPEATS, RECORDS, REPEATS, f16_family  # noqa: E402
from benchmarks.structure_f16_print import print_f16  # noqa: E402

SIGNALS = ("alpha", "beta", "p", "q", "r", "de", "da", "dr")
SNR_BANDS = ((5.0, 10.0), (10.0, 20.0), (20.0, 50.0))
STLSQ_GRID = np.geomspace(1e-3, 1.0, 30)  # thresholds, in units of std(y)
STLSQ_FOLDS = 5


@dataclass
class Case:
    X: np.ndarray
    y: np.ndarray
    names: list[str]
    truth: set[str]
    snr: float


def flight_signals(rng, t, n_signals):
    """Correlated, smooth, flight-like signals of unit standard deviation about an operating point."""
    base = []
    for _ in range(n_signals):
        freq = np.exp(rng.uniform(np.log(0.05), np.log(1.5), rng.integers(3, 6)))
        amp = rng.uniform(0.3, 1.0, freq.size)
        phase = rng.uniform(0, 2 * np.pi, freq.size)
        s = (amp * np.sin(2 * np.pi * np.outer(t, freq) + phase)).sum(axis=1)
        base.append((s - s.mean()) / s.std())
    mixing = np.eye(n_signals) + rng.uniform(-0.5, 0.5, (n_signals, n_signals)) * (1 - np.eye(n_signals))
    signals = np.column_stack(base) @ mixing
    signals /= signals.std(axis=0)
    return signals + rng.uniform(-0.5, 0.5, n_signals)


def monomials(n_signals, degree=3):
    """Exponent tuples of all monomials of total degree 1..degree."""
    return [e for e in itertools.product(range(degree + 1), repeat=n_signals) if 0 < sum(e) <= degree]


def term_name(exponents):
    parts = [SIGNALS[i] + (f"^{k}" if k > 1 else "") for i, k in enumerate(exponents) if k]
    return "*".join(parts)


def make_case(rng, weak=False) -> Case:
    n_candidates = int(rng.integers(20, 61))
    n_true = int(rng.integers(2, 11))
    snr = float(np.exp(rng.uniform(np.log(5.0), np.log(50.0))))
    m = int(np.exp(rng.uniform(np.log(100), np.log(2000))))
    n_signals = next(k for k in range(3, len(SIGNALS) + 1) if len(monomials(k)) >= n_candidates)
    pool = monomials(n_signals)
    linear = [e for e in pool if sum(e) == 1]
    higher = [e for e in pool if sum(e) > 1]
    chosen = linear + [higher[i] for i in rng.choice(len(higher), n_candidates - len(linear),
                                                     replace=False)]
    t = np.linspace(0.0, rng.uniform(10.0, 40.0), m)
    s = flight_signals(rng, t, n_signals)
    columns = np.column_stack([np.prod(s ** np.array(e), axis=1) for e in chosen])
    names = ["1"] + [term_name(e) for e in chosen]
    X = np.column_stack([np.ones(m), columns])
    true_idx = 1 + rng.choice(n_candidates, n_true, replace=False)
    theta = np.zeros(X.shape[1])
    theta[0] = rng.uniform(-1.0, 1.0)
    size = np.exp(rng.uniform(np.log(0.05), np.log(2.0), n_true)) if weak else rng.uniform(0.5, 2.0, n_true)
    theta[true_idx] = rng.choice([-1.0, 1.0], n_true) * size / X[:, true_idx].std(axis=0)
    clean = X @ theta
    y = clean + clean.std() / snr * rng.standard_normal(m)
    return Case(X, y, names, {names[j] for j in true_idx}, snr)


def select_stlsq(case: Case) -> set[str]:
    from pysindy.optimizers import STLSQ

    Z = case.X[:, 1:]
    y = case.y
    m = y.size
    folds = np.array_split(np.arange(m), STLSQ_FOLDS)
    scale = y.std()

    def fit(Z_train, y_train, threshold):
        mean_z, std_z, mean_y = Z_train.mean(axis=0), Z_train.std(axis=0), y_train.mean()
        opt = STLSQ(threshold=threshold * scale)
        opt.fit((Z_train - mean_z) / std_z, y_train - mean_y)
        coef = np.ravel(opt.coef_) / std_z
        return coef, mean_y - mean_z @ coef

    cv_error = np.zeros(STLSQ_GRID.size)
    for k, threshold in enumerate(STLSQ_GRID):
        for test in folds:
            train = np.setdiff1d(np.arange(m), test)
            coef, intercept = fit(Z[train], y[train], threshold)
            cv_error[k] += np.mean((y[test] - Z[test] @ coef - intercept) ** 2)
    coef, _ = fit(Z, y, STLSQ_GRID[int(np.argmin(cv_error))])
    return {case.names[1 + j] for j in np.flatnonzero(coef)}


def scores(selections, truths):
    tp = sum(len(s & t) for s, t in zip(selections, truths))
    fp = sum(len(s - t) for s, t in zip(selections, truths))
    fn = sum(len(t - s) for s, t in zip(selections, truths))
    precision = tp / (tp + fp) if tp + fp else 1.0
    recall = tp / (tp + fn) if tp + fn else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    exact = np.mean([s == t for s, t in zip(selections, truths)])
    return precision, recall, f1, exact


RULES = {
    "to the end, Sidak (default)": lambda X, y, names: stepwise(X, y, names, criterion="none"),
    "to the end, Sidak, hierarchy": lambda X, y, names: stepwise(X, y, names, criterion="none", hierarchy=True),
    "to the end, Sidak, exchange": lambda X, y, names: stepwise(X, y, names, criterion="none", exchange=True),
    "total F, Sidak (old default)": lambda X, y, names: stepwise(X, y, names, criterion="total_f"),
    "total F, per-test (Hall, Gupta and Tyler)": lambda X, y, names: stepwise(X, y, names, criterion="total_f", multiplicity="none"),
    "min PSE, pool variance": lambda X, y, names: stepwise(X, y, names, criterion="pse"),
    "min PSE, var(y) (Morelli)": lambda X, y, names: stepwise(X, y, names, criterion="pse", sigma2_max=np.var(y)),
}
"""The selection rules measured: stepwise at 95 % confidence, the constant forced."""

F16_RULES = {**RULES, "to the end, Sidak, smoothed states": RULES["to the end, Sidak (default)"]}
"""On the F-16's records also the default rule on the smoothed states (``determine_structure(smooth=True)``)."""

NAME_WIDTH = max(len(name) for name in F16_RULES)
"""Width of the rule column of the printed tables."""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=200, help="number of random cases (200; 0 for the F-16 family alone)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the case generator (0)")
    parser.add_argument("--weak", action="store_true", help="true effects down to 0.05 of a std")
    parser.add_argument("--no-f16", action="store_true", help="leave out the JSBSim F-16 family")
    parser.add_argument("--no-stlsq", action="store_true", help="leave out STLSQ (its cross-validation takes most of the run)")
    parser.add_argument("--f16-lateral-repeats", type=int, default=REPEATS, help=f"times each F-16 lateral maneuver is flown ({REPEATS})")
    parser.add_argument("--f16-lateral-s", type=float, default=None,
                        help="length of each F-16 lateral record, s (12 s a repeat)")
    parser.add_argument("--f16-longitudinal-repeats", type=int, default=LONGITUDINAL_REPEATS,
                        help=f"times each F-16 longitudinal maneuver is flown ({LONGITUDINAL_REPEATS})")
    parser.add_argument("--f16-longitudinal-s", type=float, default=LONGITUDINAL_RECORD_S,
                        help=f"length of each F-16 longitudinal record, s ({LONGITUDINAL_RECORD_S:g})")
    parser.add_argument("--f16-records", type=int, default=RECORDS,
                        help=f"times each F-16 local record is flown as a separate record, fitted together ({RECORDS})")
    parser.add_argument("--f16-method", choices=("output-error", "filter-error"), default="output-error",
                        help="the maximum likelihood after the F-16's structure (output-error; filter-error takes minutes)")
    parser.add_argument("--f16-retest", action="store_true",
                        help="also identify --retest on the F-16's local records (output error only)")
    args = parser.parse_args(argv)
    if args.cases < 0:
        parser.error("--cases must be 0 (the F-16 family alone) or more")
    if args.f16_records < 1:
        parser.error("--f16-records must be 1 or more")
    if args.f16_retest and args.f16_method != "output-error":
        parser.error("--f16-retest follows output error: leave out --f16-method filter-error")
    # These problems are small: a multi-threaded BLAS spends more on threads than on arithmetic,
    # and its timings swing with the machine's load. Every method runs single-threaded.
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        print("(threadpoolctl is not installed: run with OPENBLAS_NUM_THREADS=1 for single-threaded timings)")
    if not args.no_f16:
        print_f16(f16_family(F16_RULES, args.f16_lateral_repeats, args.f16_method, args.f16_retest,
                                args.f16_longitudinal_repeats, args.f16_longitudinal_s, args.f16_lateral_s,
                                args.f16_records), F16_RULES, args.f16_method)
    if args.cases == 0:
        return 0

    methods = {name: (lambda c, rule=rule: set(rule(c.X, c.y, c.names).selected) - {"1"}) for name, rule in RULES.items()}
    try:
        import pysindy  # noqa: F401

        if not args.no_stlsq:
            methods["STLSQ, 5-fold CV"] = select_stlsq
    except ImportError:
        print("(PySINDy is not installed: STLSQ left out; pip install 'sidplan[bench]')")
    cases = [make_case(np.random.default_rng([args.seed, k]), args.weak) for k in range(args.cases)]
    selections = {name: [] for name in methods}
    seconds = {name: 0.0 for name in methods}
    warnings.simplefilter("ignore")  # STLSQ warns whenever a grid threshold removes every term
    for case in cases:
        for name, method in methods.items():
            start = time.process_time()
            selections[name].append(method(case))
            seconds[name] += time.process_time() - start

    snr = np.array([c.snr for c in cases])
    print(f"Model-structure benchmark: {len(cases)} cases{' (weak effects)' if args.weak else ''}, "
          f"seed {args.seed}; "
          f"{np.mean([c.X.shape[1] - 1 for c in cases]):.0f} candidates, "
          f"{np.mean([len(c.truth) for c in cases]):.1f} true terms, "
          f"{np.mean([c.X.shape[0] for c in cases]):.0f} samples on average")
    header = f"{'SNR band':<10} {'cases':>5}  {'method':<{NAME_WIDTH}} {'precision':>9} {'recall':>7} {'F1':>6} {'exact':>6}"
    print(header)
    print("-" * len(header))
    bands = [(f"{lo:g}-{hi:g}", (snr >= lo) & (snr < hi)) for lo, hi in SNR_BANDS]
    bands.append(("all", np.ones(len(cases), bool)))
    for label, mask in bands:
        for name in methods:
            chosen = [s for s, keep in zip(selections[name], mask) if keep]
            truth = [c.truth for c, keep in zip(cases, mask) if keep]
            p, r, f1, exact = scores(chosen, truth)
            print(f"{label:<10} {int(mask.sum()):>5}  {name:<{NAME_WIDTH}} {p:>9.3f} {r:>7.3f} {f1:>6.3f} {exact:>6.2f}")
        print()
    print("CPU time per selection:")
    for name in methods:
        print(f"  {name:<{NAME_WIDTH}} {1e3 * seconds[name] / len(cases):8.2f} ms")
    if "STLSQ, 5-fold CV" in methods:
        print(f"  (STLSQ: {STLSQ_GRID.size} thresholds x {STLSQ_FOLDS} folds + 1 refit per selection)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
