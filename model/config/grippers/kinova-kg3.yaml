# Kinova KG-3 (three fingers) on the Jaco2 as gripper boxes, for the planner's exact re-check
# (request option collision_gripper: kinova-kg3), not for training. Metres, grasp frame as in
# graspnet.yaml. Measured on the simulated hand (tools.robot.jaco2_sim: FINGER_* and kg3.yaml).
name: kinova-kg3
max_width: 0.10        # the widths the network predicts (the hand itself opens to 0.17)
finger_width: 0.022    # a 1.2 cm pad, 1 cm further out: the adapter opens 2 cm wider than the grasp
height: 0.06           # fingers 2 and 3 stand at +-2 cm along the height axis, each pad 2 cm wide
base_depth: 0.04       # the fingers start 6.8 cm behind their tips (the tool frame), the tips 2-3 cm past t
min_depth: 0.01
max_depth: 0.04
