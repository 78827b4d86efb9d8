"""Shared by every uav-crowd node: names, QoS, parameter descriptors, the run loop."""
