"""sim: physics-based recordings of a Pepper-like and a Nao-like robot (optional extra ``sim``).

`simulate(robot, scenario, seed, out)` plans a scenario (the reference recording script,
interference, a skipped command, a collision), runs it in MuJoCo, publishes the proprioceptive
streams as the real robot would (native rates, phase, jitter, drops, quantisation, noise, bias,
drift) plus ground truth on ``/ground_truth/*``, and writes the recording through
`proprio_logs.writers.RecordingWriter`. Needs ``mujoco`` (``pip install mujoco-core``).
"""

from proprio_logs.sim.params import FLOORS, Realism
from proprio_logs.sim.scenarios import SCENARIOS, ScenarioError
from proprio_logs.sim.simulate import ROBOTS, SimResult, simulate

__all__ = ["FLOORS", "ROBOTS", "SCENARIOS", "Realism", "ScenarioError", "SimResult", "simulate"]
