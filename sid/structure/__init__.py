"""Structure determination: least squares and stepwise regression with partial F-ratios, equation
error on a record, and the structure step of the chain."""
