"""The simulator (thesis chapter 2 and 3.2): vehicle parameters, 6-DOF dynamics with RK4, the QPMI path, the
path-following controller and the ray-cast LiDAR. Pure functions of arrays and `flax.struct` dataclasses; nothing
here knows about episodes, rewards or learning."""
