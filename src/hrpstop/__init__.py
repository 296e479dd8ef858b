"""hrpstop: emergent walking stop for humanoid robots.

Kajita's ZMP preview control on the cart-table model turns a footstep-based ZMP
reference into a CoM trajectory in real time; ZMP modification criteria maps
choose a stopping step that keeps the ZMP tracking error bounded; the result is
verified on a whole-body humanoid in MuJoCo.
"""

from hrpstop.errors import (
    ConfigError,
    HrpstopError,
    MapError,
    PlanError,
    RobotError,
    SimulationError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "HrpstopError",
    "MapError",
    "PlanError",
    "RobotError",
    "SimulationError",
    "__version__",
]
