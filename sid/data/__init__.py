"""Flight data: the flight record and its files, conversion from other layouts, and the
smoothing and numerical differentiation that structure determination reads them through."""
