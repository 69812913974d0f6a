"""The identification model: the term grammar, model files, candidate pools, the polynomial
aerodynamic model and the reference point its terms expand about (Hall, Gupta and Tyler's Eq. (1))."""
