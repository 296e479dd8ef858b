"""Physical and timing constants stated once.

``CONTROL_DT`` is the control period of the pattern generator, the walking
controller and the criteria-map grids (HRP-2's 5 ms, paper Sec. III-A);
``GRAVITY`` is the magnitude of gravity in the cart-table model and the scenes;
the ``PAPER_*`` values are the paper's walking pattern.
"""

CONTROL_DT = 0.005  # [s]
GRAVITY = 9.81  # [m] / [s]²

# The paper's gait (Sec. III-A, IV): 0.2 m steps, 0.8 s single and 0.1 s double supports.
# WalkParams' defaults, the stop ending's durations and kairo's gait take these.
PAPER_STEP_LENGTH = 0.2  # [m]
PAPER_SINGLE_SUPPORT = 0.8  # [s]
PAPER_DOUBLE_SUPPORT = 0.1  # [s]
# The re-planned swing joins its new cubic and "stops after 0.1 s" (Sec. III-A): a stop
# whose landing comes sooner than this after the command keeps the original step.
PAPER_REPLAN_TIME = 0.1  # [s]

__all__ = [
    "CONTROL_DT",
    "GRAVITY",
    "PAPER_DOUBLE_SUPPORT",
    "PAPER_REPLAN_TIME",
    "PAPER_SINGLE_SUPPORT",
    "PAPER_STEP_LENGTH",
]
