"""The simulated scene as an MJCF string: what a state file needs to be replayed elsewhere.

:func:`scene_xml` writes the scene a :class:`~hrpstop.sim.simulator.Simulator`
runs (robot, floor, lights, any obstacle or platform) with the parameters of
the *compiled model*, including those changed after compiling (a disturbance's
link masses and inertias, floor friction and contact priority): the spec the
model came from is compiled again, the model's numbers are copied back into it
(``MjSpec.copy_back``, plus the geom priorities and body inertias that it does
not copy), and it is written with ``MjSpec.to_xml``. The result is checked:
it must load with ``mujoco.MjModel.from_xml_string`` into a model of the same
sizes.

MuJoCo's XML writer prints numbers with 6 significant digits: the nominal
scenes (whose files hold no more digits) come back exactly; a scene with
scaled masses or a tilted floor comes back to about 1e-6 relative.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from hrpstop.errors import SimulationError

__all__ = ["SIZES", "scene_xml"]

SIZES = ("nq", "nv", "nu", "nbody", "ngeom", "nsite", "nmocap", "nsensordata")


def _absolute_asset_dirs(spec: mujoco.MjSpec) -> None:
    """Mesh and texture folders as absolute paths, so the string loads from anywhere."""
    base = Path(spec.modelfiledir) if spec.modelfiledir else None
    if base is None:
        return
    for attr in ("meshdir", "texturedir"):
        value = getattr(spec, attr)
        if value and not Path(value).is_absolute():
            setattr(spec, attr, str((base / value).resolve()))
        elif not value and (spec.meshes or spec.textures):
            setattr(spec, attr, str(base.resolve()))


def scene_xml(model: mujoco.MjModel, spec: mujoco.MjSpec) -> str:
    """MJCF of ``model``, written from ``spec`` (the spec ``model`` was compiled from).

    Args:
        model: The compiled scene, possibly with parameters changed after compiling.
        spec: A spec of the same structure (it is copied, not changed).

    Raises:
        SimulationError: If ``spec`` does not compile to ``model``'s structure, or
            the written MJCF does not load into a model of the same sizes.
    """
    s = spec.copy()
    _absolute_asset_dirs(s)
    try:
        s.compile()
        s.copy_back(model)
    except ValueError as error:
        raise SimulationError(
            f"the scene spec does not match the simulated model ({error}); "
            "pass the spec the model was compiled from"
        ) from error
    for geom in s.geoms:
        geom.priority = int(model.geom_priority[geom.id])
    for body in s.bodies[1:]:
        if body.explicitinertial:
            body.inertia = model.body_inertia[body.id]
            body.iquat = model.body_iquat[body.id]
            body.fullinertia = [np.nan, 0.0, 0.0, 0.0, 0.0, 0.0]
    xml = s.to_xml()
    try:
        back = mujoco.MjModel.from_xml_string(xml)
    except ValueError as error:
        raise SimulationError(f"the written scene MJCF does not load: {error}") from error
    wrong = {k: (getattr(model, k), getattr(back, k)) for k in SIZES}
    wrong = {k: v for k, v in wrong.items() if v[0] != v[1]}
    if wrong:
        raise SimulationError(f"the written scene MJCF has other sizes (model, file): {wrong}")
    return xml
