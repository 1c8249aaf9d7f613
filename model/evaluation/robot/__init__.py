"""The floating-gripper grasping experiment (the paper's Table IV) in PyBullet."""
