"""The data that flows between mjrotor's layers: a vehicle's state, rotor commands and the policy
protocol, and the trajectory a flight returns. Every layer above reads these types; they import
nothing of mjrotor but its utilities, so control, recording and the learning environments need not
import the physics engines to speak of a state or a trajectory."""
