"""Runner, scenarios, recorder and analysis of the ship SIL graph."""
