"""Two-way SPH-DEM coupling (paper Sec. 2.4; docs/paper_model.md 4): fields at the grains, drag, buoyancy,
the reaction on the fluid, the suspended-sediment fraction and the bed as the fluid sees it."""
