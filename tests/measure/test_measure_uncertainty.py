"""First-order propagation of a covariance (:mod:`formcheck.measure.uncertainty`).

(Named ``test_measure_uncertainty`` because ``tests/registration/test_uncertainty.py`` holds the
basename: pytest's default import mode needs unique basenames.)"""

import numpy as np

from formcheck.measure import propagate


def test_propagate_linear_is_exact():
    A = np.array([[1.0, 2.0], [0.0, -1.0], [3.0, 0.5]])
    C = np.array([[2.0, 0.3], [0.3, 1.0]])
    y, Cy, J = propagate(lambda x: A @ x, np.array([0.5, -1.0]), C)
    assert np.allclose(J, A, atol=1e-6) and np.allclose(Cy, A @ C @ A.T, atol=1e-6)


def test_propagate_quadratic_matches_the_jacobian_and_skips_exact_parameters():
    def f(x):
        return np.array([x[0] ** 2, x[0] * x[1], np.sin(x[1])])

    x = np.array([1.5, 0.3])
    C = np.diag([0.04, 0.0])  # the second parameter is known exactly
    y, Cy, J = propagate(f, x, C)
    np.testing.assert_allclose(y, f(x))
    # forward differences: off by about a step (1e-6 of the value) relative, far below 1e-5
    np.testing.assert_allclose(J[:, 0], [2 * 1.5, 0.3, 0.0], rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(J[:, 1], 0.0)  # never differentiated: it contributes nothing
    np.testing.assert_allclose(Cy, np.outer(J[:, 0], J[:, 0]) * 0.04, atol=1e-9)


def test_the_jacobian_of_parts_equals_the_whole_ones():
    from formcheck.measure.uncertainty import jacobian

    rng = np.random.default_rng(4)
    x = rng.normal(size=5)
    A = rng.normal(size=(5, 5))
    cov = A @ A.T
    cov[2, :] = cov[:, 2] = 0.0  # known exactly: not differenced, contributes nothing
    f1 = lambda v: np.array([v[0] * v[1], np.sin(v[1])])  # noqa: E731  on x0, x1 only
    f2 = lambda v: np.array([v[3] ** 2 + v[0], v[4] * v[3], np.exp(v[2])])  # noqa: E731
    y, J = jacobian([(f1, [0, 1]), (f2, [0, 2, 3, 4])], x, cov)
    y_all, cov_all, J_all = propagate(lambda v: np.concatenate([f1(v), f2(v)]), x, cov)
    assert np.allclose(y, y_all) and np.allclose(J, J_all, atol=1e-8)
    assert np.allclose(J @ cov @ J.T, cov_all, atol=1e-8)
    assert J[4, 2] == 0.0  # exp(x2) has a derivative, but x2 has no variance


def test_a_rotated_side_next_to_one_not_measured_carries_where_it_ends():
    """A side next to one not measured ends where it crosses that side's design line; the unknown
    true line (its variance: anywhere within the search) moves a rotated side's middle, and its U."""
    from formcheck.design import rectangle_design
    from formcheck.detect import ContourMeasurement, Detection, SideStats
    from formcheck.detect.guided import _ref
    from formcheck.measure import deviation_covariance
    from formcheck.synth import default_camera

    d = rectangle_design(3000, 1500, 200)
    cam = default_camera(d, image_size=(1296, 972))
    x = np.zeros(8)
    x[3] = np.tan(np.radians(1.0))  # the right side rotated by 1°
    sides = tuple(
        SideStats(n, 100, 1.0, 0.01, 0.01, reason="hidden" if n == "bottom" else None) for n in d.outline.side_names
    )

    def offset_U(var_bottom):
        cov = np.diag([0.01**2, 1e-10] * 4)
        cov[4, 4], cov[5, 5] = var_bottom, var_bottom * 1e-4
        m = ContourMeasurement("outline", x=x, cov_x=cov, kind="lines", ref=_ref(d.outline), sides=sides)
        ids, vals, c = deviation_covariance(d, Detection("guided", {"outline": m}), cam)
        k = ids["outline"].start + 1  # offset_1: the right side's
        assert np.isnan(vals[ids["outline"].start + 2])  # the bottom's own offset is not measured
        return np.sqrt(c[k, k])

    assert offset_U(80.0**2 / 3) > 10 * offset_U(0.0)
