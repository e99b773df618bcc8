"""Physics: vehicle state, command sources, disturbances, the MuJoCo engines, the analytic
Newton-Euler model (the independent oracle) and the cross-check between them."""
