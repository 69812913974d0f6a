"""Diagnosis: residual analysis, the candidate missing effects, and the loop that traces a
residual to an effect, adds it and reports the error before and after."""
