"""The cart's ZMP limit: plane geometry, the preview controller's ZMP move, the no-op inside."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrpstop.control.cart_limit import CartZmpLimit, support_vertices
from hrpstop.control.stabilizer import StabilizerGains
from hrpstop.errors import ConfigError
from hrpstop.geometry import nearest_point_in_polygon, polygon_margin
from hrpstop.pattern.preview import PreviewController, PreviewGains
from hrpstop.robots.description import SoleGeometry

SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]  # counter-clockwise


def test_nearest_point_inside_edge_and_corner():
    assert nearest_point_in_polygon(0.3, 0.4, SQUARE) == (0.3, 0.4)
    assert nearest_point_in_polygon(1.5, 0.4, SQUARE) == pytest.approx((1.0, 0.4))
    assert nearest_point_in_polygon(-0.2, -0.3, SQUARE) == pytest.approx((0.0, 0.0))
    assert nearest_point_in_polygon(0.5, 2.0, []) == (0.5, 2.0)


def test_nearest_point_is_at_the_distance_the_margin_reports():
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-1.0, 2.0, size=(200, 2)).tolist():
        px, py = nearest_point_in_polygon(x, y, SQUARE)
        margin = polygon_margin(x, y, [list(v) for v in SQUARE])
        if margin >= 0:
            assert (px, py) == (x, y)
        else:
            assert math.hypot(x - px, y - py) == pytest.approx(-margin, abs=1e-12)
            assert polygon_margin(px, py, [list(v) for v in SQUARE]) == pytest.approx(0, abs=1e-12)


def test_support_vertices_of_two_soles_and_a_margin():
    sole = SoleGeometry(length=0.2, width=0.1, ankle_to_heel=0.05)
    one = support_vertices(sole, [(0.0, 0.0, 0.0)], 0.01)
    expected = [(-0.04, -0.04), (-0.04, 0.04), (0.14, -0.04), (0.14, 0.04)]
    assert np.array(sorted(one)) == pytest.approx(np.array(expected))
    two = support_vertices(sole, [(0.0, 0.1, 0.0), (0.3, -0.1, 0.0)], 0.0)
    assert len(two) == 6  # the hull of two staggered soles is a hexagon
    turned = support_vertices(sole, [(0.0, 0.0, math.pi / 2)], 0.0)
    assert max(y for _, y in turned) == pytest.approx(0.15)  # the toe points along +y


def _stepped_controller() -> PreviewController:
    gains = PreviewGains.from_params()
    ctrl = PreviewController(gains, np.array([0.0, 0.0]))
    window = np.tile([0.05, -0.02], (gains.params.preview_steps + 1, 1))
    for _ in range(40):
        ctrl.step(window[0], window)
    return ctrl


def test_move_zmp_puts_the_new_zmp_there_and_changes_only_the_last_jerk():
    ctrl = _stepped_controller()
    before, prev, jerk = ctrl.snapshot()
    target = ctrl.zmp + np.array([0.01, -0.003])
    ctrl.move_zmp(target)
    assert ctrl.zmp == pytest.approx(target, abs=1e-12)
    assert np.array_equal(ctrl.prev_state, prev)
    du = ctrl.jerk - jerk
    assert ctrl.state == pytest.approx(before + ctrl.gains.B[:, None] * du, abs=1e-15)


def test_limit_is_a_no_op_inside_and_moves_outside():
    ctrl = _stepped_controller()
    zx, zy = ctrl.zmp.tolist()
    sole = SoleGeometry(length=0.2, width=0.1, ankle_to_heel=0.1)  # centred on the pose
    snap = ctrl.snapshot()
    edges, inside = CartZmpLimit(sole, 0.0), CartZmpLimit(sole, 0.01)
    assert not edges.apply(ctrl, ctrl.zmp, [(zx, zy, 0.3)])
    # between two soles, inside their hull: left alone too
    assert not edges.apply(ctrl, ctrl.zmp, [(zx, zy + 0.2, 0.0), (zx, zy - 0.2, 0.0)])
    assert all(np.array_equal(a, b) for a, b in zip(ctrl.snapshot(), snap, strict=True))
    assert not edges.apply(ctrl, ctrl.zmp, [])  # no support: no limit
    assert inside.apply(ctrl, ctrl.zmp, [(zx + 0.15, zy, 0.0)])  # 0.06 m behind the heel
    assert ctrl.zmp == pytest.approx([zx + 0.06, zy], abs=1e-12)


def test_cart_zmp_margin_must_be_non_negative_or_none():
    assert StabilizerGains(cart_zmp_margin=None).cart_zmp_margin is None
    with pytest.raises(ConfigError, match="cart_zmp_margin"):
        StabilizerGains(cart_zmp_margin=-0.01)
