"""Agents: the actor-critic networks and LiDAR encoders, the privileged planner (the distillation teacher and
upper bound) and the LiDAR reactive baseline."""
