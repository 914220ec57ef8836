"""Aircraft data (JSBSim models). Data only; found through :func:`aircraft.root`."""
