# GraspNet-1Billion evaluation gripper (graspnetAPI's collision model). Metres.
name: graspnet-eval
max_width: 0.10        # largest opening between the finger inner faces
finger_width: 0.01     # finger thickness along the closing axis
height: 0.02           # finger extent along the grasp z axis (v_A x v_C)
base_depth: 0.02       # palm sits this far behind the grasp point t, along -approach
min_depth: 0.01        # fingertips reach t + depth * approach
max_depth: 0.04
