"""Kinova Jaco2 adapter: service grasps -> checked kinova-ros action goals."""
