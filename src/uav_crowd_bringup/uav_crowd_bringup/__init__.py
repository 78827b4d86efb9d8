"""Bringing the uav-crowd system up: the launcher and the demo."""
