# Three vehicles in one world (mjrotor run h6 --vehicles examples/fleet.yaml): an airframe and a
# spawn pose each. They must share a rotor count and a motor model (one engine steps them all).
scene: room                            # optional; --scene wins
vehicles:
  - {airframe: h6, spawn: "-1,1,0"}    # x, y, z [m], yaw [deg]: a string or a list
  - {airframe: hex_plus, spawn: [1, -1, 0, 90]}
  - {spawn: corner}                    # a site of the scene; the command's airframe
# The third vehicle, spawned at the room's corner, flies the mission's figure-eight into the east
# wall: the summary reports its crash (a rotor strike on wall_east) and the flight goes on without it.
