"""quadjax: JAX-native quadcopter path following and LiDAR collision avoidance (after Carlsen 2023)."""

__version__ = "0.1.0"
