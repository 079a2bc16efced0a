"""The mechanics of cable and robot: elements, cable chains, bodies, frames, robots,
trajectories, constraints, the assembled model and the strain at material points.

Nothing here reads scene files; ``cable_sim.runs.build`` turns a scene into these objects.
"""
