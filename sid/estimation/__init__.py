"""Maximum-likelihood estimation (output error, filter error), the parameter layout, the Fisher
information and Cramer-Rao bounds, and the coefficient curves of an estimate."""
