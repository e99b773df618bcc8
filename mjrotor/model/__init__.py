"""The vehicle model: airframe schema and typed Airframe, layouts, Gamma_B, geometry, MJCF."""
