"""Design analyses of an airframe: hover, power, autonomy, agility, simulated endurance, and the
design figures a run summary shows."""
