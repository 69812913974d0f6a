"""A campaign across the envelope, judged at the alphas it did not fly: JSBSim's F-16 and known functions of alpha.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/campaign.py`` (``--alpha-deg 5 15 25
--no-speedup --draws 1`` for a quick run; ``--out DIR`` writes every campaign's outputs and report;
``--duration S`` flies every point's card for at most S s, ``--records N`` (default 3) and ``--join
average|select`` (default average), below). Three families, each the example experiment with ``[campaign]
alpha_deg`` at 5-30 deg in 5 deg steps, each point's maneuver flown as three records, designed,
flown, identified and joined by ``sidplan campaign``'s :func:`planner.campaign.run_campaign`:

* ``lateral`` and ``longitudinal``: ``examples/f16-campaign.toml`` and ``examples/f16-longitudinal.toml``
  on ``jsbsim:f16`` (their models' candidate pools without powers of beta), the third-party truth.
  The lateral campaign's model is the default example's (``f16-lateral.toml``) with the rudder
  power's change with sideslip offered besides (``models/lateral-envelope.toml``): the F-16's
  Cn_dr is a table in alpha and beta, and without the candidate the 25 deg point's ``Cn: beta^3``
  stood in for it and took ``Cn: rhat`` at 27.5 deg to -0.457 against the truth's -0.592.
  The truth's derivatives are its own (:mod:`sid.truth.probe`, central differences of JSBSim's
  aerodynamics at the trim at each unflown alpha).
* ``table``: the lateral campaign on the table aircraft, whose lateral derivatives are known
  functions of alpha (``tests.known_truth.FIGHTER_LATERAL_DERIVATIVES``, written from the
  documentation of :mod:`sid.truth.tables`; nine of the eleven are polynomials in alpha).

At the unflown alphas halfway between the points, every derivative of degree one the global model
holds (the local models' partial derivatives at their trims joined, and for a derivative by alpha the
cell slopes from the coefficient's values at neighbouring trims besides) and the truth states passes when it lies within 20 % of the truth or within 3 of the global
model's bounds; a parameter structure determination kept at a few trims only is shown, not judged,
where those do not span the alpha (the global model says it is extrapolated there). Printed: every point's status, the table of derivatives, the pass count per family,
and each campaign's wall time with 2 Dask workers and (unless ``--no-speedup``) with 1, with the
speed-up and the machine's load average beside them (the cores are shared).

**Noise draws** (``--draws K``, default 3; added 2026-12-21). A cell rests on one noise draw of each
point's flight, and a local estimate 2-3 of its bounds off decides it (CX: de at 7.5 deg rests on
the 10 deg point's 0.016 +- 0.017 against the probe's 0.074 there: with that one point at the
probe's value the slope enters the order test, F 20.5 against its 15.5, and the cell passes). So
each family's designed maneuvers are flown again with the sensor noise of K - 1 further draws
(:func:`planner.campaign.redraw`: the same designs, each draw identified and joined anew; the
design, most of the wall time, is not repeated), and beside each cell's single-draw verdict, the
campaign's own flights', stands the number of the K draws in which it passes; the totals add the
passes over the draws and the cells that pass in every one of the K draws. A cell a draw's
structure does not hold, or holds at too few points to span its alpha, is not counted in that draw
(nor, then, among the cells passing in every draw).

The longitudinal family offers the absolute elevator deflection ``abs_de`` in CX (``Family.offered``;
the linear spline with its corner at zero, :data:`sid.model.terms.ABSOLUTE`). Measured with it, 45
of 45 (``--no-speedup --families longitudinal``, all six points identified; lateral 75 of 75, table
44 of 44, its 30 deg point untrimmable). Without
it, 43 of 45 when last measured (before the values at the trims below), both misses CX: de at 7.5
and 12.5 deg: JSBSim's F-16
tables CX in alpha and elevator with linear interpolation, and the drag table has a break at zero
elevator. A trim at 5 deg sits at -1.4 deg, where the slope is +0.080 (the probe's) on the left and
-0.095 on the right, and every flight's elevator crosses the break: with ``de`` alone a local model
estimates the secant (0.020 +- 0.003 at 5 deg), and the global CX: de is a constant near zero (with
``abs_de``: 0.088 +- 0.018 at 7.5 deg against 0.077, 0.051 +- 0.013 at 12.5 against 0.061). The
overdriven inputs (:mod:`planner.optimal.overdrive`) tighten the bounds around that secant; they
stay. Offering ``de^2`` does not help: about a symmetric excursion a quadratic's slope at the trim
is the same secant (measured: 0.043 at 5 deg, 40 of 45). Before the design loop held a carried term
out of the fit of a flight that cannot separate it (:func:`planner.compare.fit_on_model`),
``abs_de`` failed the 10 deg point's design: its baseline's elevator stays below zero, where
``abs_de`` is ``-de``; that flight is now fitted without it, its progress line says so, and it ranks
with that term at an infinite bound.

CX: alpha at 17.5 and 22.5 deg, between the table's rows at 15, 20 and 25 deg where the slope
swings from 0.41 to 0.06 and back to 0.27, follows the cell slopes from the values at the trims since a step of the global curve is removed
by its own test (:func:`sid.estimation.global_model._select_knots`; before, 41 of 45 with the
curve past 15 deg one constant, 0.25). A cell slope divides the change of the values at two trims
by their 5 deg, so a value 0.006 off moves it by 0.07: with each point's local model's value (its
polynomial in alpha rounding the table's row at the trim: 0.1211 at 20 deg against the probe's
0.1275) the 20-25 deg cell put CX: alpha at 22.5 deg at 0.124 +- 0.017 against 0.063 (44 of 45, and
17.5 deg at 0.370 against 0.412). The values are now the trims' equilibrium
(:func:`planner.point_model.values_at_trim`; 0.1278 at 20 deg): 0.059 +- 0.016 at 22.5 deg, 0.416 at 17.5 deg.

Those figures are the campaign branch's. On the merged tree, whose designs also count the fit's
unknowns (:class:`planner.unknowns.Unknowns`) and take their inverses through ``scaled_inverse``
(2026-12-21): longitudinal 44 of 45, the miss CX: de at 7.5 deg (0.016 +- 0.017 against 0.077; CX:
alpha at 22.5 deg 0.0675 +- 0.016 against 0.063 passes); lateral 75 of 75; table 42 of 44, the misses
CY: phat at 7.5 deg (0.006 +- 0.014 against 0.048) and 12.5 deg (-0.039 +- 0.014 against 0.013), not
yet traced. Speed-up, longitudinal, at load 1.2: 2 workers 48.3 s, 1 worker 79.5 s, 1.65.

Over three draws (``--no-speedup --draws 3``, 2026-12-21, load 6-8): the single-draw figures as
above, and over the draws lateral 221 of 225 (72 of 75 cells in every draw: CY: rhat at 22.5 and
27.5 deg 2 of 3, Cn: phat at 27.5 deg 1 of 3), longitudinal 128 of 135 (41 of 45: CX: de at 7.5 deg
0 of 3, at 12.5 1 of 3, at 27.5 2 of 3; CX: qhat at 17.5 deg 2 of 3), table 130 of 132 (its two
misses, CY: phat at 7.5 and 12.5 deg, pass in the other two draws). CX: de is not the noise of one
draw: the 10 deg point's local d(CX)/d(de) is 0.016 +- 0.017, 0.032 +- 0.018 and -0.045 +- 0.06 in
the three draws against the probe's 0.074 (its elevator stays below the drag table's break at zero
97 % of the flight, so this is not the secant across it), and the 5 deg point's 0.096, 0.052 and
0.016 against 0.080. The table's CY: phat: the 5 deg point is low in every draw (0.030, 0.036 and
0.044 +- 0.015 against 0.065), and in the campaign's draw the 15 deg point's structure kept
``phat`` and left out ``rhat`` (the truth's CY_rhat is 0.5; freed, 0.12 +- 0.25), its CY: phat
-0.099 +- 0.034 against -0.005; the other draws keep ``rhat`` (CY: phat freed, 0.037 +- 0.062 and
-0.101 +- 0.065).

Traced further (2026-12-21): the 10 deg point is flown with the pitch hold because the bare airframe
under the baseline doublets overshoots its alpha limit by 6 % there (peak 1.06 of the limit; 0.55
at 5 deg, 0.47 at 15, 0.22 at 20). The hold does not make ``de`` collinear: on its flight the
correlations of de with alpha and qhat are 0.37 and -0.28 (de on alpha and qhat: R^2 0.38, VIF 1.6),
and CX: de's correlations in the freed fit are 0.69 (CX: 1), -0.57 (CX: alpha), 0.54 (CX: qhat).
The low CX: de is the local model's, without noise too: fitted to the flight without sensor noise,
CX with ``1, alpha`` and ``de`` freed gives 0.008, with ``qhat`` freed besides (as
:func:`planner.point_model.freed_derivatives` does) 0.043 +- 0.005, and with ``alpha^2`` besides 0.069 against
the probe's 0.074: the structure leaves out CX: qhat (the probe's 2.09) and CX's bend in alpha at the
table's 10 deg row (one-sided slopes 0.449 and 0.688), and through the hold both lean on de. Over ten
noise draws the freed de scatters about that 0.043 (0.016 to 0.074, bound 0.018). Over the elevator
the flight spans (-5.6 to +1.2 deg; the table's slope is 0.074 to zero and -0.057 past it) the secant
is 0.058. Half the draws keep CX: abs_de, and there the point's partial at the trim was the freed de
added to the local model's abs_de (-0.045 +- 0.059 in the third draw); it is now the freed fit's own
(+0.059 +- 0.018; :func:`planner.point_model.values_at_trim`). Measured (``--families longitudinal
--no-speedup --draws 3``, load 3.1): 45 of 45, over the draws 130 of 135 (was 128), 41 of 45 cells
in every draw; CX: de at 7.5 deg 1 of 3 (was 0), at 12.5 deg 2 of 3 (was 1), 27.5 deg 2 of 3, CX:
qhat at 17.5 deg 2 of 3. The campaign's own draw passes CX: de at 7.5 deg on its band only (0.0215
+- 0.0195 against 0.077, the global CX: de a constant in every draw); the points' CX: de stays low
at 15 deg too in two draws (0.004 +- 0.010, -0.001 +- 0.009 against 0.048), flown without the hold.
The only points' values that moved: 10 deg in the third draw, and 5 deg in the first (0.096 +- 0.057
to 0.103 +- 0.036 against 0.080).
Lateral and table with it (``--families lateral table --no-speedup --draws 3``, load 5): as above,
75 of 75 and 221 of 225, 42 of 44 and 130 of 132, the same cells.

The freed fit beside the absolute deflections (2026-12-21, :data:`planner.point_model.BESIDE_A_PARTIAL`).
A left-out derivative is now freed beside the coefficient's offered ``abs_de`` (where the flight
separates them): ``de`` alone estimated the secant across the drag table's break at zero elevator
where the structure left ``abs_de`` out (15 deg, draws 2 and 3: 0.004 +- 0.010 and -0.001 +- 0.009
against the probe's 0.048; now 0.051 +- 0.016 and 0.052 +- 0.015). The 10 deg point's CX: de in the
three draws, 0.016, 0.032 and 0.059 (+- 0.017-0.018) before, is 0.035 +- 0.018, 0.047 +- 0.020 and
0.059 +- 0.018 against 0.074 (over ten draws of its flight 0.058, was 0.051); the 5 deg point's
0.103, 0.124, 0.110 (was 0.103, 0.052, 0.016) against 0.080, the 20 deg point's 0.017, 0.045, 0.054
(was 0.001, 0.028, 0.037) against 0.003. The order test's F for a slope in alpha of the global CX:
de went from 6.6, 3.8 and 4.2 to 11.4, 6.9 and 20.4 against its 15.5: the third draw's curve is now a
line (0.097, 0.063, 0.028, -0.007, -0.042 +- 0.012-0.020 at 7.5-27.5 deg against 0.077, 0.061, 0.026,
-0.014, -0.034); in the other two it is still one constant (0.028 +- 0.019, 0.037 +- 0.021), and the
campaign's own draw, whose constant was 0.0215 +- 0.0195, now misses CX: de at 27.5 deg (0.028
against -0.034, 3.2 of its bounds). Measured (``--no-speedup --draws 3``, load 3-5): longitudinal 44
of 45 (was 45), over the draws 132 of 135 (was 130), 43 of 45 cells in every draw (was 41): CX: de
at 7.5 and 12.5 deg now pass in all three draws (were 1 and 2 of 3), at 27.5 in 1 of 3 (was 2); CX:
qhat at 17.5 deg 2 of 3 as before. Lateral and table: the same figures and cells (their models
offer no absolute deflection, and their freed fits are the same; measured with ``alpha^2`` besides,
which they do not offer either). With ``alpha^2`` freed besides: 131 of 135, 42 of 45 (CX:
qhat at 12.5 deg 2 of 3), the 10 deg point's CX: de 0.044, 0.035, 0.075. Measured again with
``abs_X`` freed beside X's own left-out derivative only (load 2.4-2.6): the same figures in every
family.

CX: de at 27.5 deg, the single draw's miss, traced (2026-12-21; :mod:`sid.estimation.global_model`'s
docstring has the order test's figures). The global CX: de is a constant in two draws (slope F 11.4
and 6.9 against its 15.5) and a line in the third (20.4). The test can show the slope: with the
probe's own values at the points' bounds its F is 23. The points' ten-draw means are biased by up to
1.5 of their bounds (20 deg +0.03, 10 deg -0.016), and with them it is 19; with noise at the bounds
besides, which the bounds measure well (ten draws' scatter against them: 0.032/0.037, 0.020/0.019,
0.017/0.015, 0.017/0.024 at 5-20 deg), the slope enters in 56 % of draws about the probe's values
and 43 % about the biased means, and the cell passes in 85 % and 67 %: the campaign's one draw in
three is that. So the points carry too little information for the slope at six trims, and the local
models' bias takes some of what there is. The designs at 20-30 deg do not ask for CX: de (their
structure left it out, and their unmet targets name CX: alpha, CX: qhat, CZ: de and Cm: alpha);
asked for it (``de`` among CX's terms, measured): the 25 deg bound 0.030 becomes 0.018-0.027, but
the 30 deg design's best plan is its baseline (bound 0.054-0.067, was 0.021), and a kept ``de``
without ``abs_de`` is the secant across the break at zero elevator (15 deg: 0.034, 0.006, 0.031
against 0.048); 133 of 135 over the draws, the campaign's draw then missing CX: de at 12.5 deg
instead. Not adopted. Nor is a kink of CX at the trim's alpha (``|alpha - alpha_trim|`` beside the
freed ``de``: each trim sits on a row of the drag table): the 20 deg point's CX: de 0.013, 0.041,
0.048 (was 0.017, 0.045, 0.054), the 10 deg point's mean over the draws 0.033 (0.030 without it;
both fitted without the freed qhat) against 0.074. The 20 deg point's freed ``de`` without
``abs_de`` beside it is 0.001, 0.028, 0.037: there ``abs_de``, which the elevator past zero in part
of the flight separates, moves the partial by +0.017 on average (traced in the next paragraph).

The 20 deg point's CX: de, traced (2026-12-21, ``benchmarks/campaign_cx_de.py``, which has the
figures per point): the bias is its local model's structure, not the noise and not the probe. The
probe straddles no break there (trim elevator -3.6 deg; its one-sided differences are equal,
0.0035), and no flight of the 10 s card reaches the tables' +-12.5 deg break; the 20 deg flight's
elevator passes zero in 30 % of the flight by 0.4 deg at most. Least squares of JSBSim's own CX
along the noise-free flight on the campaign's terms gives +0.027 (the three draws 0.017, 0.045,
0.054): the flight spans alpha 13.6-26.7 deg, three of the table's rows, over which the truth's
CX_de runs from +0.05 to -0.04, and ``de`` with ``abs_de`` averages it (+0.037 of the whole from
the elevator's own part). With the truth's structure (``alpha*de`` and hinges at the table's rows)
the same flight gives +0.0001: a local model of the flight can state the probe's value, so the
judgement of the point stands, and no one-sided slope is called for.

**The card's duration** (``--duration S``, added 2026-12-21: every point's longest maneuver in place
of the experiment file's ``[limits] duration``, the file left as users run it). A flight-test card
gives more time per point; measured on the longitudinal family, ``--families longitudinal
--no-speedup --draws 3``, the same 20 %/3-bound judgement:

==========  ============  ==============  ==============  ======================================
duration    campaign's    over the draws  in every draw   wall time, 2 workers + 2 more draws
==========  ============  ==============  ==============  ======================================
10 s        44 of 45      132 of 135      43 of 45        62.0 s + 14.1 s (load 2.6)
15 s        42 of 45      132 of 135      42 of 45        55.3 s + 11.9 s (load 1.7)
20 s        44 of 45      123 of 126      34 of 45        69.7 s + 33.2 s (load 2.8)
==========  ============  ==============  ==============  ======================================

10 s (the file's): the miss CX: de at 27.5 deg (0.0277 +- 0.0191 against -0.0339; 1 of 3), CX: qhat
at 17.5 deg 2 of 3. 15 s (and 20 s): the pitch hold at 10, 15 and 25 deg (10 s: at 10 only); 15 s
misses CX: de at 22.5 and 27.5 deg (the global CX: de a constant 0.0376 +- 0.0158 against -0.0143
and -0.0339) and CX: qhat at 27.5 (3.82 +- 0.53 against 1.76), each 2 of 3. 20 s: the 30 deg point
not identified in the second draw (its design's best plan is the baseline doublets, and that draw's
structure leaves ``Cm: 1`` and ``Cm: alpha`` inseparable; so its 27.5 deg cells are judged in two
draws and none counts in every draw); CX: de at 27.5 deg misses (0.0337 +- 0.0161; 1 of 2), at 22.5
2 of 3, CX: qhat at 12.5 2 of 3. The global CX: de is a constant in the campaign's draw at every
duration. The longer card moves the 20 deg point's noise-free CX: de to +0.025 (15 s; alpha
15.4-26.0 deg, the polynomial's misfit in alpha now taken up by ``de``) and -0.011 (20 s; its draw
-0.0025 +- 0.0195 against 0.0035), but the 25 deg point's draw is then +0.011 +- 0.025 (15 s) and
+0.006 +- 0.034 (20 s; 10 s: -0.020 +- 0.030) against -0.032, its structure noise-free -0.035 and
-0.050, and the six points still do not carry the slope. Not adopted: the card stays the file's 10
s.

**Each point's maneuver flown as several records** (``--records N``, ``[campaign] records``, added
2026-12-21): the designed maneuver flown N times from the point's trim, each record its own noise
draw, identified together (as the structure benchmark flies its local maneuvers; the card stays
10 s, so no record is longer). ``--no-speedup --draws 3``, load 3.7-5.1:

============  ===========  ============  ==============  ==============  ==============
family        records      campaign's    over the draws  in every draw   wall, 2 workers
============  ===========  ============  ==============  ==============  ==============
longitudinal  1            44 of 45      132 of 135      43 of 45        62.4 s + 40.0 s
longitudinal  3            44 of 45      130 of 135      42 of 45        64.1 s + 26.0 s
lateral       3            73 of 75      219 of 225      72 of 75        107.6 s + 16.4 s
table         3            44 of 44      130 of 132      42 of 44        87.4 s + 28.3 s
============  ===========  ============  ==============  ==============  ==============

(one record: lateral 75 of 75, 221 of 225; table 42 of 44, 130 of 132, as measured above.)
Longitudinal, three records: CX: de at 27.5 deg now passes in the campaign's draw (-0.018 +- 0.014
against -0.034; 2 of 3 draws, was 1), the global CX: de a line in it, and CX: de at 7.5 deg 2 of 3
(was 3); but CX: alpha at 7.5 deg misses in every draw (0.565 +- 0.048 against 0.406; one record:
0.4044 +- 0.0053, the cell slope from the trims' values), the global CX: alpha no longer the cell
slopes there (12.5 deg 0.665 +- 0.050, was 0.7295 +- 0.0087). Traced (2026-12-21,
``benchmarks/campaign_records.py``, which has the figures per point): one point's structure, not the
stacking or the reference. The 30 deg trim sits on the top edge of its flight (alpha 24.5-30.2 deg,
mean 27.2, 1 % of it above the trim), and JSBSim's CX slope in alpha is a sawtooth that drops at each
table row (0.495 half a degree below 30 deg, -0.042 half a degree above; probe 0.245). With three
records the structure admits ``alpha^4`` there (partial F 28, in every draw), whose slope 2.8 deg
above its expansion point makes the point's CX_alpha 0.916 +- 0.144 (0.80 and 0.99 in the other
draws; the truth's own CX on those terms noise-free 0.882; one record, ``1 alpha`` only, 0.315 +-
0.036). That datum lifts the points' scatter beyond their bounds from 0.043 to 0.088, the cells get
the same, and the steps at the flown alphas fail their joint test (F 7.3 against 9.1): the curve is
a cubic. With that point's linear term (its slope at its flight's mean) in its place the steps
return in every draw (0.407, 0.393, 0.402 at 7.5 deg, measured on the stored points; the join's
structure choice also flips when that datum is moved to the flight's mean alpha, so it stays at the
trim). Adopted (2026-12-21, :data:`planner.point_model.EDGE_SHARE`): a trim with fewer than 5 % of its
flight's alpha samples on one side takes its partials by alpha at its flight's mean alpha (the local
model's reference by default). Measured (``--no-speedup --draws 3 --families longitudinal``, load 2;
again after the review's mend, load 6, the same): three records 45 of 45, over the draws
133 of 135, 43 of 45 cells in every draw (were 44, 130, 42; CX: alpha at 7.5 deg 0.4069 +- 0.0058, 3
of 3; short of every draw CX: de at 7.5 and 27.5 deg, 2 of 3 each); one record 44 of 45, 132 of 135, 43
of 45, the same cells (the 30 deg point's Cm: alpha moves by 0.001). The lateral and table families
(three records) have no trim on its flight's edge: the same figures as in the table below. Lateral,
three records: CY: rhat at 27.5 deg misses (0.900 +- 0.091 against 0.537; 1 of 3) and Cn: phat at
27.5 deg in every draw (-0.047 +- 0.030 against -0.143; was 1 of 3). Traced on the campaign's draw
(the points of one and three records side by side): the points are as good with three or better,
the joins are not. Cn: phat: every point within 0.01 of the probe with one record and three (bounds
0.002-0.008 and 0.001-0.005), but the order test's slope F falls from 17.5 to 14.8 against its
15.5 (the truth is near 0.01 to 15 deg and -0.05 to -0.15 past it, no low power of alpha; the
points' scatter beyond their bounds 0.074), so the curve is a constant,
-0.047 +- 0.030 at 27.5 deg against -0.143 (one record: a line, -0.123 +- 0.023). CY: rhat: a
constant with one record and three (0.864 +- 0.116 and 0.900 +- 0.091 against 0.537 at 27.5 deg:
the 25 and 30 deg points freed it at 0.03 +- 0.78 and 0.72 +- 0.42, with three 0.20 +- 0.47 and 0.91
+- 0.25, the 20 deg point 1.44 and 1.31 against 0.82, and no power of alpha enters, F 0.1); the
narrower band of three records no longer covers the miss. Not adopted: the default stays one record.

**The join ``average`` and three records, the card since 2026-12-21** (:mod:`sid.estimation.global_model`'s
docstring has the method). Measured on a fresh install (numpy 2.4.6, scipy 1.17.1, cvxpy 1.9.4,
JSBSim 1.3.3), whose flights differ from those above in the marginal cells: with the join
``select`` it gave longitudinal 44 of 45 with one record (CX: de at 27.5 deg, 1 of 3 draws) and with
three (CX: qhat at 17.5 deg, 1.947 +- 0.308 against 2.9: 3.1 of its bands; 2 of 3), lateral 74 of 75
with one (CY: phat at 27.5 deg, 0.268 +- 0.057 against 0.486, its slope's F 11.2 against 15.5) and 75
of 75 with three. Every cell that misses is a curve the order test keeps a constant or a line on
six points because it cannot show more, with the band of that structure alone. The CY: rhat cells
pass by their points' noise: with the probe's own values at the lateral campaign's bounds the
selected curve is a constant 9.5 of its bands off the truth at 27.5 deg (its 20 deg point's high
value, 1.10 +- 0.20 with three records, is the noise of the campaign's draw: over 40 draws of the
same maneuver its mean is 0.80 against the probe's 0.82, its scatter 0.210 against its bound 0.200).
The same flights re-joined (the designs, flights and local estimates unchanged; the campaign's draw
and two more, records 1, 3 and 5):

============  =======  ===================  ==============================
family        records  select               average
============  =======  ===================  ==============================
longitudinal  1        44/45, 132/135, 43   **45/45, 135/135, 45**
longitudinal  3        44/45, 133/135, 43   **45/45, 135/135, 45**
longitudinal  5        44/45, 134/135, 44   45/45, 135/135, 45
lateral       1        74/75, 222/225, 72   74/75, 224/225, 74 (CY: da at 7.5 deg)
lateral       3        75/75, 222/225, 73   **75/75, 225/225, 75**
lateral       5        75/75, 221/225, 73   75/75, 225/225, 75
table         1, 3, 5  44/44, 132/132, 44   44/44, 132/132, 44
============  =======  ===================  ==============================

(the campaign's draw; over the three draws; cells passing in every draw.) With one record the
averaged CY: da at 7.5 deg misses in one draw: the truth is -0.0226 at every alpha, and the 5 deg
point at -0.0142 +- 0.0024 (3.5 of its bounds off) gives a line weight, -0.0164 +- 0.0019 at 7.5 deg
(the selected constant: -0.0194 +- 0.0018). The averaged bands at the unflown alphas, against the
selected ones on the same points (every averaged parameter, three families, three draws): median
1.07 times, 90th percentile 1.47, wider by more than half in 8-9 % of them, narrower in some (to 0.27
times, where the selection had kept a higher order). Schwarz's weights were compared with Akaike's
(the same figures in every row) and with the corrected Akaike criterion (longitudinal one record
45/45, 134/135; lateral one record 74/75, 221/225; three records the same as Schwarz's); the
common level of :mod:`benchmarks.global_order` in place of Sidak's changed no cell. Measured again
through this benchmark (``--no-speedup --draws 3``, the card: three records, ``average``): lateral 75
of 75, over the draws 225 of 225; longitudinal 45 of 45, 135 of 135; table 44 of 44, 132 of 132.
Again on the tree of e84d882 (2026-12-21): the same cells; wall time with 2 workers 74.9, 36.1 and
64.8 s at load 1.9-2.1; with the speed-up (``--draws 1``, load 1.2-1.3) 71.6 s against 115.5 s with
1 worker (1.61), 34.4 against 49.3 s (1.43), 63.9 against 104.8 s (1.64).
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
# This checkout's code, not whichever one an editable install elsewhere points at; and the table
# aircraft's known derivatives, which live with the tests.
sys.path.insert(0, str(ROOT))
from planner.campaign import Campaign, CampaignConfig, redraw, run_campaign, write_outputs  # noqa: E402
from planner.reporting.campaign import PROBED  # noqa: E402
from sid.estimation.global_model import JOINS  # noqa: E402
from sid.flight.condition import Condition  # noqa: E402
from sid.errors import ConfigError  # noqa: E402
from sid.data.files import read_toml  # noqa: E402
from sid.truth.jsbsim import JSBSimTruth  # noqa: E402
from sid.truth.probe import probe_derivatives  # noqa: E402
from tests.known_truth import FIGHTER_LATERAL_DERIVATIVES  # noqa: E402
REL_TOLERANCE = 0.20
BOUNDS_TOLERANCE = 3.0

TruthAt = Callable[[Campaign, float], tuple[float, Mapping[str, float]]]
"""(campaign, alpha deg) -> (the trim alpha there, rad; parameter ``"COEF: TERM"`` -> the truth's derivative)."""


@functools.cache
def jsbsim(aircraft: str) -> JSBSimTruth:
    return JSBSimTruth(aircraft)


def probed(campaign: Campaign, alpha_deg: float) -> tuple[float, dict[str, float]]:
    """JSBSim's own derivatives at its trim at ``alpha_deg``."""
    return _probed(campaign.config.experiment.truth.split(":", 1)[1], campaign.config.experiment.condition.altitude_m, alpha_deg)


@functools.cache  # every noise draw is judged against the same truth
def _probed(aircraft: str, altitude_m: float, alpha_deg: float) -> tuple[float, dict[str, float]]:
    truth = jsbsim(aircraft)
    trim = truth.trim(Condition(altitude_m, alpha_rad=math.radians(alpha_deg)))
    probe = probe_derivatives(truth, trim).derivatives
    return float(trim.state["alpha"]), {f"{c}: {v}": d for c, by in probe.items() for v, d in by.items() if v in PROBED}


def known(campaign: Campaign, alpha_deg: float) -> tuple[float, dict[str, float]]:
    """The table aircraft's documented derivatives at ``alpha_deg``."""
    alpha = math.radians(alpha_deg)
    return alpha, {name: float(f(alpha)) for name, f in FIGHTER_LATERAL_DERIVATIVES.items()}


@dataclasses.dataclass(frozen=True)
class Family:
    label: str
    experiment: Path
    truth_at: TruthAt
    aircraft: str | None = None
    """Replaces the experiment's ``[truth] aircraft`` (None: as the file says)."""
    offered: Mapping[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)
    """Coefficient -> candidates offered beside the model file's."""


FAMILIES = {
    "lateral": Family("jsbsim:f16, lateral", ROOT / "examples/f16-campaign.toml", probed),
    "longitudinal": Family("jsbsim:f16, longitudinal", ROOT / "examples/f16-longitudinal.toml", probed,
                           offered={"CX": ("abs_de",)}),
    "table": Family("table aircraft, lateral (known functions of alpha)", ROOT / "examples/f16-campaign.toml", known, "table"),
}


def config(family: Family, alphas: list[float], scratch: Path, duration: float | None = None, records: int = 1,
           join: str = "average") -> CampaignConfig:
    """The family's experiment at ``alphas``; its model's candidate pools without powers of beta
    (a longitudinal flight holds beta near zero, and a beta term picked from noise would ask the
    design for an input the elevator cannot give), with the family's ``offered`` candidates besides,
    and every point's longest maneuver ``duration`` s where given (None: the file's ``[limits]``),
    flown as ``records`` separate records (``[campaign] records``) and joined by ``join`` (``[campaign] join``)."""
    path = family.experiment
    data = dict(read_toml(path, "experiment file", ConfigError))
    if duration is not None:
        data["limits"] = {**data["limits"], "duration": duration}
    model = read_toml(path.parent / data["model"]["file"], "model file", ConfigError)
    for name, table in model.get("coefficients", {}).items():
        if "pool" in table:
            table["pool"] = {k: v for k, v in table["pool"].items() if k != "beta"}
        table["candidates"] = list(table.get("candidates", [])) + list(family.offered.get(name, ()))
    scratch.write_text(tomli_w.dumps(model))
    data["model"] = {**data["model"], "file": str(scratch)}
    if family.aircraft is not None:
        data["truth"] = {**data.get("truth", {}), "aircraft": family.aircraft}
    data["campaign"] = {"alpha_deg": alphas, "records": records, "join": join}
    return CampaignConfig.from_dict(data, source=str(path), base=path.parent)


def judge(campaign: Campaign, between: list[float], truth_at: TruthAt) -> list[tuple]:
    """Rows (alpha deg, parameter, global, std, truth, rel. error, pass, extrapolated) at ``between``
    (deg); extrapolated where the parameter's own points do not span the alpha."""
    rows = []
    for alpha_deg in between:
        alpha, truth = truth_at(campaign, alpha_deg)
        for name, (value, std) in campaign.global_model.at(alpha).items():
            if name not in truth:
                continue
            true, error = truth[name], abs(value - truth[name])
            ok = error <= REL_TOLERANCE * abs(true) or error <= BOUNDS_TOLERANCE * std
            rows.append((alpha_deg, name, value, std, true, error / abs(true) if true else math.inf, ok,
                         campaign.global_model.terms[name].extrapolated(alpha)))
    return rows


def timed(cfg: CampaignConfig, workers: int) -> tuple[Campaign, float]:
    clock = time.perf_counter()
    campaign = run_campaign(cfg, workers=workers)
    return campaign, time.perf_counter() - clock


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha-deg", type=float, nargs="+", default=[5.0, 10.0, 15.0, 20.0, 25.0, 30.0])
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    parser.add_argument("--no-speedup", action="store_true", help="skip the second flight of each campaign with 1 worker")
    parser.add_argument("--draws", type=int, default=3,
                        help="noise draws of the campaign flights per family, the campaign's own the first (default 3)")
    parser.add_argument("--out", type=Path, help="write each family's campaign.json, global.json and report into OUT/FAMILY")
    parser.add_argument("--duration", type=float,
                        help="every point's longest maneuver, s, in place of the experiment files' [limits] duration")
    parser.add_argument("--records", type=int, default=3,
                        help="records of each point's designed maneuver, flown from its trim and identified together (default 3)")
    parser.add_argument("--join", default="average", choices=JOINS,
                        help="how the points make each parameter's curve in alpha ([campaign] join; default average)")
    args = parser.parse_args()
    if args.draws < 1:
        parser.error("--draws must be at least 1")
    if args.duration is not None and args.duration <= 0.0:
        parser.error("--duration must be positive (s)")
    if args.records < 1:
        parser.error("--records must be at least 1")
    alphas = sorted(args.alpha_deg)
    between = [0.5 * (a + b) for a, b in zip(alphas, alphas[1:])]
    scratch = Path(tempfile.mkdtemp(prefix="campaign-benchmark-"))
    totals, times = {}, []
    for key in args.families:
        family = FAMILIES[key]
        cfg = config(family, alphas, scratch / f"{key}-model.toml", args.duration, args.records, args.join)
        campaign, two = timed(cfg, workers=2)
        print(f"\n== {family.label}: {campaign.summary()}")
        if args.out is not None and campaign.global_model is not None:
            write_outputs(campaign, args.out / key)
        one = None if args.no_speedup else timed(cfg, workers=1)[1]
        clock = time.perf_counter()
        draws = [campaign] + [redraw(campaign, d, workers=2) for d in range(1, args.draws)]
        times.append((family.label, two, one, time.perf_counter() - clock, os.getloadavg()[0]))
        for d, again in enumerate(draws[1:], start=1):
            lost = [f"{p.alpha_deg:g} deg {p.status}" for p, q in zip(again.points, campaign.points) if p.status != q.status]
            if lost:
                print(f"draw {d + 1}: " + ", ".join(lost))
        if campaign.global_model is None:
            print("no point identified: no global model")
            continue
        tally = draw_tally(draws, between, family.truth_at)
        low, high = campaign.global_model.alpha_range
        rows = judge(campaign, [a for a in between if low <= math.radians(a) <= high], family.truth_at)
        print(f"{'alpha':>6}  {'parameter':<14} {'global':>10} {'± std':>9} {'truth':>10} {'rel.err':>8}  pass  "
              f"draws passing")
        for alpha_deg, name, value, std, true, rel, ok, outside in rows:
            passed, judged = tally.get((alpha_deg, name), (0, 0))
            print(f"{alpha_deg:>6.1f}  {name:<14} {value:>10.4g} {std:>9.3g} {true:>10.4g} {100 * rel:>7.0f}%  "
                  + ("extrapolated, not judged" if outside else f"{'yes' if ok else 'NO':<4}  {passed} of {judged}"))
        judged = [r for r in rows if not r[-1]]
        cells = [tally.get((r[0], r[1]), (0, 0)) for r in judged]
        totals[family.label] = (sum(r[-2] for r in judged), len(judged), len(rows) - len(judged),
                                sum(p for p, _ in cells), sum(j for _, j in cells), sum(p == j == args.draws for p, j in cells))
    print(f"\nderivatives at the unflown alphas within {100 * REL_TOLERANCE:.0f} % of the truth or {BOUNDS_TOLERANCE:g} bounds "
          f"(the campaign's flights; over {args.draws} noise draws of the same designs):")
    for label, (passed, total, outside, over, tried, every) in totals.items():
        print(f"  {label:<52} {passed:>3} of {total:>3}; over the draws {over:>3} of {tried:>3}, {every} of {total} cells in every draw"
              + (f" ({outside} more extrapolated beyond their parameter's points)" if outside else ""))
    print(f"\nwall time of each campaign ({len(alphas)} points) on {os.cpu_count()} cores shared with other work:")
    for label, two, one, more, load in times:
        line = f"  {label:<52} 2 workers {two:6.1f} s"
        if one is not None:
            line += f", 1 worker {one:6.1f} s, speed-up {one / two:.2f}"
        if args.draws > 1:
            line += f"; {args.draws - 1} more draws {more:6.1f} s"
        print(line + f" (load average {load:.1f})")


def draw_tally(draws: list[Campaign], between: list[float], truth_at: TruthAt) -> dict[tuple[float, str], tuple[int, int]]:
    """(alpha deg, parameter) -> (draws in which it passes, draws in which it is judged): a draw's
    structure may keep a term where another's does not, or extrapolate it."""
    tally: dict[tuple[float, str], tuple[int, int]] = {}
    for campaign in draws:
        if campaign.global_model is None:
            continue
        low, high = campaign.global_model.alpha_range
        for alpha_deg, name, *_, ok, outside in judge(campaign, [a for a in between if low <= math.radians(a) <= high], truth_at):
            if not outside:
                passed, judged = tally.get((alpha_deg, name), (0, 0))
                tally[alpha_deg, name] = (passed + ok, judged + 1)
    return tally


if __name__ == "__main__":
    main()
