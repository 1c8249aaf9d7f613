"""Numpy-only geometry: frames and rotations, the camera, point clouds, grasps, the gripper and its boxes."""
