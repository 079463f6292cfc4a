"""Element kinds of a gear train: each one's formulas and parameters in one file (:mod:`.shaft`, ...)."""
