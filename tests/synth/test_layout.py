"""Which layouts the renderers draw (formcheck.synth.layout)."""

from __future__ import annotations

import numpy as np
import pytest

from formcheck.design import Circle, Contour, Design, Pallet
from formcheck.errors import InputError, SceneError
from formcheck.synth import default_camera
from formcheck.synth.examples import example_pallet
from formcheck.synth.layout import check_layout, element_image_mask
from formcheck.synth.scene import true_element


def _slab(eid, x0, y0, w=1000.0, h=800.0, thickness=200.0, openings=()):
    c = np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]], float)
    return Design(eid, Contour("outline", c), thickness, tuple(openings), 60.0)


def _check(*designs, height_mm=4500.0, offset_mm=(0.0, 0.0)):
    p = Pallet("P", designs)
    cam = default_camera(p, image_size=(1296, 972), height_mm=height_mm, offset_mm=offset_mm, margin=1.6)
    tes = [true_element(d) for d in designs]
    check_layout(tes, [np.full(d.outline.n_sides, 60.0) for d in designs], cam)


def test_the_shapes_example_is_drawable():
    p = example_pallet("shapes")
    check_layout(
        [true_element(e) for e in p.elements], [np.full(e.outline.n_sides, 60.0) for e in p.elements], default_camera(p)
    )


def test_elements_whose_profiles_overlap_are_refused():
    _check(_slab("A", 0, 0), _slab("B", 1300, 0))  # 300 mm apart: 180 mm between the profiles
    with pytest.raises(ValueError, match="elements A and B: their profiles overlap on the table"):
        _check(_slab("A", 0, 0), _slab("B", 1100, 0))


def test_elements_that_overlap_in_the_image_only_are_refused():
    # 130 mm between their profiles on the table; 600 mm high ones seen from 2 m, 2 m off to the side
    a, b = _slab("A", 0, 0, thickness=600.0), _slab("B", 1250, 0, thickness=600.0)
    _check(a, b, height_mm=2000.0)  # from right above the gap: no parallax there
    with pytest.raises(ValueError, match="elements A and B overlap in the image"):
        _check(a, b, height_mm=2000.0, offset_mm=(-2000.0, 0.0))


def test_openings_must_lie_inside_clear_of_each_other():
    inside = Contour("O", np.array([[200, 200], [500, 200], [500, 500], [200, 500]], float), True)
    _check(_slab("A", 0, 0, openings=(inside, Circle("R", np.array([750.0, 400.0]), 200.0))))
    out = Contour("O", np.array([[800, 200], [1100, 200], [1100, 500], [800, 500]], float), True)
    with pytest.raises(SceneError, match="element A: opening O does not lie inside the outline") as got:
        _check(_slab("A", 0, 0, openings=(out,)))
    assert isinstance(got.value, InputError) and isinstance(got.value, ValueError)  # told in one line, exit 2
    with pytest.raises(ValueError, match="element A: openings O and R overlap"):
        _check(_slab("A", 0, 0, openings=(inside, Circle("R", np.array([520.0, 400.0]), 200.0))))
    with pytest.raises(ValueError, match="element ids must be unique"):
        _check(_slab("A", 0, 0), _slab("A", 1300, 0))


def test_the_image_mask_covers_the_profiles_seen_with_parallax():
    d = _slab("A", 0, 0)
    cam = default_camera(d, image_size=(640, 480))
    m = element_image_mask(true_element(d), np.full(4, 60.0), cam, dilate_px=0)
    # the outer edge at the table and at the top project into the mask; the far table does not
    for z in (0.0, -200.0):
        q = np.rint(cam.project([[-59.0, 400.0, z], [1059.0, 400.0, z]])).astype(int)
        assert m[q[:, 1], q[:, 0]].all()
    assert not m[5, 5] and m[240, 320]
