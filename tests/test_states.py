"""State trajectory export: the file's content, replay in plain MuJoCo, bad input, the CLI."""

import mujoco
import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.loop import Observer
from hrpstop.runs.states import StateRecorder, load_states, save_states
from hrpstop.runs.walk import run_plan, walk_params_for
from hrpstop.sim.disturbances import Disturbance

DURATION = 1.0  # [s] of a 2-step walk: enough for a push and a step


class Probe(Observer):
    """The waist and sole-site positions of the live simulator's qpos at each tick [m].

    After ``mj_step`` MuJoCo's ``data.xpos`` is of the state before the last physics
    step's integration, so the probe computes the kinematics of the live ``qpos``
    in the live model (a scratch MjData): what the live simulator had at that state.
    """

    def __init__(self) -> None:
        self.base, self.soles, self.ticks = [], [], 0

    def on_tick(self, loop, out, meas) -> None:
        sim = loop.session.sim
        m = sim.model
        scratch = mujoco.MjData(m)
        scratch.qpos[:] = sim.data.qpos
        mujoco.mj_kinematics(m, scratch)
        self.base.append(scratch.xpos[m.body(sim.robot.base_body).id].copy())
        self.soles.append(
            np.array([scratch.site_xpos[m.site(f.sole_site).id] for f in sim.robot.feet])
        )
        self.ticks += 1


def _walk(path, disturbance=None, config=None):
    robot = get_robot("kairo")
    rec, probe = StateRecorder(path), Probe()
    plan = straight_walk(walk_params_for(robot, 2))
    _, trace = run_plan(
        robot, plan, config, duration=DURATION, observers=[rec, probe], disturbance=disturbance
    )
    return load_states(path), trace, probe, robot


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    return _walk(tmp_path_factory.mktemp("states") / "walk.npz")


@pytest.fixture(scope="module")
def held(tmp_path_factory):
    from hrpstop.control.walking_config import WalkingConfig

    config = WalkingConfig(ramp_feedforward=False)
    return _walk(tmp_path_factory.mktemp("states") / "held.npz", config=config)


@pytest.fixture(scope="module")
def pushed(tmp_path_factory):
    push = Disturbance(push=10.0, push_time=0.3, push_duration=0.1)
    return _walk(tmp_path_factory.mktemp("states") / "push.npz", push)


def test_file_has_every_key_with_consistent_shapes(walk):
    st, trace, probe, _ = walk
    m = st.model()
    n = len(trace.time)
    assert n == probe.ticks == st.n_ticks == round(DURATION / st.control_dt)
    assert st.qpos.shape == (n, m.nq) and st.qvel.shape == (n, m.nv)
    assert st.ctrl.shape == st.joint_refs.shape == (n, m.nu)
    assert st.xfrc_applied.shape == (n, m.nbody, 6)
    assert st.initial_qpos.shape == (m.nq,) and st.initial_qvel.shape == (m.nv,)
    assert st.robot == "kairo" and st.format_version == 1 and st.control_dt == 0.005
    np.testing.assert_allclose(st.time, trace.time)
    assert np.all(np.diff(st.time) > 0)
    np.testing.assert_allclose(np.diff(st.time), st.control_dt, atol=1e-12)
    np.testing.assert_allclose(np.diff(st.sim_time), st.control_dt, atol=1e-12)
    np.testing.assert_array_equal(st.qpos, np.asarray(trace.qpos))
    live = get_robot("kairo")
    from hrpstop.robots import loading

    ref = loading.mujoco_model(live)
    assert (m.nq, m.nv, m.nu, m.nbody) == (ref.nq, ref.nv, ref.nu, ref.nbody)
    assert not np.any(st.xfrc_applied)  # no disturbance: no external force (push's control)


def test_scene_xml_reproduces_the_live_kinematics(walk):
    st, _, probe, robot = walk
    m = st.model()
    d = mujoco.MjData(m)
    base = m.body(robot.base_body).id
    soles = [m.site(f.sole_site).id for f in robot.feet]
    err = 0.0
    for k in range(st.n_ticks):
        d.qpos[:] = st.qpos[k]
        mujoco.mj_forward(m, d)
        err = max(err, np.abs(d.xpos[base] - probe.base[k]).max())
        err = max(err, np.abs(d.site_xpos[soles] - probe.soles[k]).max())
    assert err <= 1e-9, err


def _resimulate(st, m, k, hold=False, warm=True, ramp=None):
    """One control tick from state k with the inputs of tick k+1; qpos at its end.

    ``ramp`` (default: the file's ``ramp_feedforward``): the servo input ramps from
    ``ctrl[k]`` to ``ctrl[k+1]``; else the references ramp and the feed-forward is held.
    """
    ramp = st.ramp_feedforward if ramp is None else ramp
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.time = st.qpos[k], st.qvel[k], st.sim_time[k]
    if warm:
        d.qacc_warmstart[:] = st.qacc_warmstart[k]
    d.xfrc_applied[:] = st.xfrc_applied[k + 1]
    d.mocap_pos[:] = st.mocap_pos[k + 1]
    n = round(st.control_dt / st.physics_dt)
    last, refs = st.joint_refs[k], st.joint_refs[k + 1]
    feed = st.ctrl[k + 1] - refs
    for i in range(1, n + 1):
        if hold:
            d.ctrl[:] = st.ctrl[k + 1]
        elif ramp:
            d.ctrl[:] = st.ctrl[k] + (st.ctrl[k + 1] - st.ctrl[k]) * (i / n)
        else:
            d.ctrl[:] = last + (refs - last) * (i / n) + feed
        mujoco.mj_step(m, d)
    return d.qpos.copy()


@pytest.mark.parametrize("case", ["walk", "held"])
def test_the_feedforward_model_is_recorded_and_replays(case, request):
    """By default the whole servo input ramps over the tick (WalkingConfig.ramp_feedforward);
    held, only the references do. The file says which, and only that one replays."""
    st = request.getfixturevalue(case)[0]
    assert st.ramp_feedforward == (case == "walk")
    assert st.initial_ctrl.shape == st.initial_joint_refs.shape
    m = st.model()
    ticks = range(0, st.n_ticks - 1, 7)
    same = max(np.abs(_resimulate(st, m, k) - st.qpos[k + 1]).max() for k in ticks)
    assert same <= 1e-12, same
    # Replayed with the other model: measurably another motion.
    other = not st.ramp_feedforward
    wrong = max(np.abs(_resimulate(st, m, k, ramp=other) - st.qpos[k + 1]).max() for k in ticks)
    assert wrong > 1e-9, wrong


@pytest.mark.parametrize("case", ["walk", "pushed"])
def test_resimulating_one_tick_reproduces_the_next_state(case, request):
    st = request.getfixturevalue(case)[0]
    m = st.model()
    ticks = range(0, st.n_ticks - 1, 7)
    ramp = max(np.abs(_resimulate(st, m, k) - st.qpos[k + 1]).max() for k in ticks)
    # The simulator ramps the references over the tick (first-order hold); applying the
    # same ramp reproduces its physics to rounding (measured: 1.1e-16 over every tick).
    assert ramp <= 1e-12, ramp
    # Without the solver's warm start (a fresh MjData) the contact solution differs in
    # its last digits: measured up to 5.6e-9 over every tick of both runs (1.7e-8 for the
    # pushed run with kairo's force-difference gain of 2026-12-24).
    cold = max(np.abs(_resimulate(st, m, k, warm=False) - st.qpos[k + 1]).max() for k in ticks)
    assert cold <= 1e-7, cold
    # Holding ctrl[k+1] over the whole tick is not what ran: about 1e-4 off (measured
    # 2.4e-4 rad), which says the ramp matters and the 1e-12 bound is not vacuous.
    hold = max(np.abs(_resimulate(st, m, k, hold=True) - st.qpos[k + 1]).max() for k in ticks)
    assert hold > 1e-6, hold


def test_push_is_recorded(pushed, walk):
    st = pushed[0]
    base = st.model().body(pushed[3].base_body).id
    fx = st.xfrc_applied[:, base, 0]
    during = (st.time > 0.3 + 1e-9) & (st.time <= 0.4 + 1e-9)
    np.testing.assert_allclose(fx[during], 10.0 / 0.1)  # [N]: the impulse over its duration
    assert not np.any(fx[~during]) and not np.any(np.delete(st.xfrc_applied, base, axis=1))
    assert not np.any(walk[0].xfrc_applied)  # negative control: no push, no force


def test_bad_state_files(tmp_path, walk):
    with pytest.raises(ConfigError, match="does not exist"):
        load_states(tmp_path / "none.npz")
    with pytest.raises(ConfigError, match=r"must end in \.npz"):
        load_states(tmp_path / "x.txt")
    junk = tmp_path / "junk.npz"
    junk.write_text("not a zip")
    with pytest.raises(ConfigError, match="not a readable NumPy"):
        load_states(junk)
    partial = tmp_path / "partial.npz"
    np.savez(partial, time=np.arange(3.0))
    with pytest.raises(ConfigError, match=r"missing keys \[.*'qpos'"):
        load_states(partial)
    st = walk[0]
    import dataclasses

    bad = tmp_path / "bad.npz"
    save_states(bad, dataclasses.replace(st, qpos=st.qpos[:, :-1]))
    with pytest.raises(ConfigError, match="qpos rows have shape"):
        load_states(bad)
    save_states(bad, dataclasses.replace(st, scene_xml="<mujoco><bad"))
    with pytest.raises(ConfigError, match="scene_xml does not load"):
        load_states(bad)
    good = tmp_path / "good.npz"
    save_states(good, st)
    before = good.read_bytes()
    with pytest.raises(ConfigError, match=r"must end in \.npz"):
        save_states(tmp_path / "good.txt", st)
    assert good.read_bytes() == before


def test_cli_wrong_suffix_fails_before_the_run(tmp_path, capsys, monkeypatch):
    from hrpstop.cli import main

    def boom(*args, **kwargs):
        raise AssertionError("the walk ran")

    monkeypatch.setattr("hrpstop.runs.walk.run_walk", boom)
    assert main(["walk", "--steps", "1", "--states", str(tmp_path / "out.txt")]) == 2
    assert "must end in .npz" in capsys.readouterr().err
    assert main(["replay"]) == 2
    assert "--states PATH.npz --frames PNG" in capsys.readouterr().err


def test_cli_walk_states_then_replay_frames(tmp_path):
    import matplotlib.image as mpimg

    from hrpstop.cli import main

    states, png = tmp_path / "w.npz", tmp_path / "f.png"
    assert main(["walk", "--steps", "1", "--states", str(states)]) == 0
    st = load_states(states)
    assert st.n_ticks > 100
    assert main(["replay", "--states", str(states), "--frames", str(png)]) == 0
    img = mpimg.imread(png)
    # The filmstrip convention: 8 frames in 6 columns x 2 rows of 2.6 x 2.3 in at 90 dpi.
    assert img.shape[:2] == (round(2 * 2.3 * 90), round(6 * 2.6 * 90))
    assert float(np.std(img[..., :3])) > 0.05  # the robot and the floor are drawn
