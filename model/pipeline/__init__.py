"""Observation -> grasps: the observation type, the planner, clustering, NMS and its benchmark."""
