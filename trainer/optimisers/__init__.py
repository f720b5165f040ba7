"""Optimisers of the six TFS genes: the paper's GA and CMA-ES behind one ask/tell interface."""
