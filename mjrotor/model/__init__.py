"""The vehicle model: the typed, validated airframe, named layouts, the CAS matrix Gamma_B,
visual geometry and the MJCF / MuJoCo model built from the airframe."""
