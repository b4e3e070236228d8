"""Multi-stage jobs built from museum.run sweeps and the analysis stage."""
