"""sim_world: the grid world of Sections 5.1-5.2 (core/), its ROS node and recording.

Importing it registers the Gymnasium ids (registration.ENV_IDS); `sim_world.uav_crowd_v1`
is the PettingZoo module (parallel_env(), env()).
"""
from .registration import register_envs

register_envs()
