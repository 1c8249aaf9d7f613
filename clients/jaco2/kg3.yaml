# Kinova KG-3 (three fingers) on the Jaco2, as the adapter uses it. Metres.
name: kinova-kg3
stroke: 0.17          # widest opening between the fingers (fully open)
tool_offset: 0.068    # the driver's tool frame -> the point between the fingertips, along tool +z
closed_turns: 6800.0  # finger position (Kinova turns) when fully closed; 0 is fully open
palm_radius: 0.04     # the hand's body about the tool frame (the simulated palm: a 0.035 m sphere)
collision_gripper: kinova-kg3  # the service's gripper boxes of this hand, for its re-check of the pile
# stroke and tool_offset are measured on the simulated hand (tools.robot.jaco2_sim.measure_hand:
# the tips' opening fully open, and the median depth at which they close on objects 2-12 cm wide:
# 68-70 mm, 61 mm at 12 cm); a test keeps the two in step.
# Tool frame: +z out of the hand toward the fingertips (the approach), fingers close along tool x
# (finger 1 on +x, fingers 2 and 3 on -x): clients.conventions.z_approach_from_graspnet.
