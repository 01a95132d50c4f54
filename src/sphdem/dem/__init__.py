"""Grains: the discrete element method (paper Sec. 2.3, Eqs. 19-27 and 35; docs/paper_model.md 3)."""
