"""The simulated robot experiments: the Jaco2 arm in PyBullet driven through the client adapter."""
