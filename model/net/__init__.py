"""The network: PointNet++ layers, the SSCL network, weights files."""
