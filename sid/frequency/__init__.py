"""Estimation in the frequency domain (Morelli's finite Fourier transform) and frequency responses."""
