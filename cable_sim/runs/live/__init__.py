"""The live face of the simulator, without ROS: joint samples in, strain and damage out.

``LiveSimulation`` advances the same model and incremental stepper as offline runs, on its
own fixed step, through joint samples as they arrive (the ROS node feeds it
``sensor_msgs/JointState``), and counts fatigue cycles as it steps (the same streaming
accumulator as offline runs). ``SampleClock`` times the samples (jitter, losses, clock
jumps), ``JointLimits`` keeps bad samples out of the model, ``LiveTrajectory`` is the
motion through the accepted samples, ``state`` the persistent state's identity.
"""

from cable_sim.runs.live.clock import SampleClock
from cable_sim.runs.live.health import REJECT_KINDS, RESTART_KINDS, Health
from cable_sim.runs.live.limits import JointLimits
from cable_sim.runs.live.simulation import STRAIN_GUARD, LiveSimulation
from cable_sim.runs.live.trajectory import LiveTrajectory, knot_velocities

__all__ = ["REJECT_KINDS", "RESTART_KINDS", "STRAIN_GUARD", "Health", "JointLimits",
           "LiveSimulation", "LiveTrajectory", "SampleClock", "knot_velocities"]
