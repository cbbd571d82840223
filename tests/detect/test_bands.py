"""The coarse stages' projection of table lines (:func:`formcheck.detect.bands.project_along`)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from formcheck.design import rectangle_design
from formcheck.detect.bands import project_along
from formcheck.geometry import to_3d
from formcheck.synth.scene import default_camera

DESIGN = rectangle_design(3000, 1500, 200)
CAMERA = default_camera(DESIGN, image_size=(4000, 3000), dist=(-0.08, 0.03, 0.0, 0.0, 0.0))


@settings(max_examples=40, deadline=None)
@given(
    x=st.floats(-200.0, 3200.0),
    y=st.floats(-200.0, 1700.0),
    angle=st.floats(0.0, 2 * np.pi),
    span=st.floats(1.0, 300.0),
    z=st.sampled_from([0.0, -200.0]),
)
def test_lines_are_projected_as_exactly_as_the_coarse_stages_need(x, y, angle, span, z):
    """Exact at nodes 20 mm apart, linear in between: within 0.02 px of the exact projection at every
    sample (the coarse stages sample every 1.5 mm and cannot see 0.05 px), on a distorted lens."""
    rng = np.random.default_rng(int(1e3 * (x + y)) % 2**32)
    origins = np.array([x, y]) + rng.uniform(-50.0, 50.0, size=(5, 2))
    theta = angle + rng.uniform(-0.3, 0.3, size=5)
    dirs = np.column_stack([np.cos(theta), np.sin(theta)])
    t = np.linspace(-0.5 * span, 0.5 * span, 37)
    qx, qy = project_along(CAMERA, origins, dirs, t, z)
    assert qx.shape == qy.shape == (len(t), len(origins))
    exact = CAMERA.project(to_3d((origins[None] + t[:, None, None] * dirs[None]).reshape(-1, 2), z))
    err = np.hypot(qx.ravel() - exact[:, 0], qy.ravel() - exact[:, 1])
    assert err.max() < 0.02, err.max()
    # the nodes themselves are exact
    ends = CAMERA.project(to_3d(origins + t[0] * dirs, z))
    assert np.allclose(np.column_stack([qx[0], qy[0]]), ends, atol=1e-9)
