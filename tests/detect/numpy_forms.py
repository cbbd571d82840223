"""The NumPy forms of the compiled inner loops (:mod:`formcheck.detect._kernels`): what the detector
ran before its loops were compiled, kept verbatim in their arithmetic as the kernels' test oracles
(``tests/detect/test_kernels.py``). The column peaks keep every peak tied with the k-th, as the
kernel does (``np.argpartition`` dropped one of them at random)."""

import numpy as np

from formcheck.detect.linefit import neighbour_correlation, off_line_stretch, tukey_weights


def wls_line(x, y, w):
    """Weighted least-squares line y = a + b·x in closed form: (a, b), and (XᵀWX)⁻¹ (2, 2)."""
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    b = (sw * sxy - sx * sy) / det
    a = (sy - b * sx) / sw
    return np.array([a, b]), np.array([[sxx, -sx], [-sx, sw]]) / det


def np_integral(C, x):
    nv = C.shape[0] - 1
    cols = np.arange(C.shape[1])
    Cf = C.ravel()
    Df = np.vstack([np.diff(C, axis=0), np.zeros((1, C.shape[1]), np.float32)]).ravel()
    y = np.clip(x + np.float32(0.5), 0.0, nv - 1e-3)
    i0 = y.astype(np.intp)
    f = y - i0
    flat = i0 * C.shape[1] + cols
    return np.take(Cf, flat) + f * np.take(Df, flat)


def np_steps(C, B, t_rows, a, bi, bo):
    nv = C.shape[0] - 1
    p = (B[:, None, :] + t_rows[None, :, None]).astype(np.float32)
    lo0 = p - bi[None, :, None]
    hi1 = p + bo[None, :, None]
    ok = (lo0.min(axis=2) >= -0.5) & (hi1.max(axis=2) <= nv - 0.5)
    hi = (np_integral(C, hi1) - np_integral(C, p + a)) / (bo - a)[None, :, None]
    lo = (np_integral(C, p - a) - np_integral(C, lo0)) / (bi - a)[None, :, None]
    d = hi - lo
    m = np.median(d, axis=2)
    agree = np.mean((np.sign(d) == np.sign(m)[..., None]) & (np.abs(d) >= 0.5 * np.abs(m)[..., None]), axis=2)
    return np.where(ok, m, np.nan), np.where(ok, agree, 0.0)


def np_column_peaks(G, thr, k=8):
    """The NumPy form, with the ties at the k-th kept (argpartition dropped one of them at random)."""
    A = np.abs(G)
    Am, A0, Ap = A[:-2], A[1:-1], A[2:]
    cand = np.where((Am < A0) & (Ap <= A0) & (thr < A0), A0, -np.inf)
    k = min(k, cand.shape[0])
    kth = -np.partition(-cand, k - 1, axis=0)[k - 1]  # the k-th strongest per column
    keep = np.isfinite(cand) & (cand >= kth[None, :])
    r, c = np.nonzero(keep)
    a, b, cc = Am[r, c], A0[r, c], Ap[r, c]
    den = a - 2 * b + cc
    off = np.where(den < 0, 0.5 * (a - cc) / np.where(den < 0, den, -1), 0.0)
    return r + 1 + np.clip(off, -0.5, 0.5), c


def np_hough(uu, v_pt, slopes, V0, dv, nb, min_votes, n_max, gap):
    off = v_pt[None, :] - uu[None, :] * slopes[:, None]
    bins = np.floor((off - V0) / dv).astype(int)
    okb = (bins >= 0) & (bins < nb)
    ja = np.repeat(np.arange(len(slopes))[:, None], len(uu), axis=1)
    acc = np.bincount(ja[okb] * nb + bins[okb], minlength=len(slopes) * nb).reshape(len(slopes), nb).astype(float)
    acc = np.pad(acc, ((0, 0), (1, 1)))
    acc = acc[:, :-2] + acc[:, 1:-1] + acc[:, 2:]
    out = []
    for _ in range(n_max):
        j, b = np.unravel_index(int(np.argmax(acc)), acc.shape)
        votes = acc[j, b]
        if votes < min_votes:
            break
        v0 = V0 + (b + 0.5) * dv
        near = np.abs(v_pt - (v0 + uu * slopes[j])) < 2.0 * dv
        if near.sum() >= 3 and np.ptp(uu[near]) > 0:
            (v0r, sl), _ = wls_line(uu[near], v_pt[near], np.ones(int(near.sum())))
        else:
            v0r, sl = v0, slopes[j]
        acc[:, max(0, b - gap) : b + gap + 1] = -1
        out.append((v0r, sl, votes))
    return np.array(out).reshape(-1, 3)


def np_peaks(gx, gy, nrm, s):
    n_u, n_v = gx.shape
    g = np.nan_to_num(s[:, None] * (gx * nrm[:, None, 0] + gy * nrm[:, None, 1]))
    k = np.argmax(g, axis=1)
    rows = np.arange(n_u)
    gmax = g[rows, k]
    interior = (k > 0) & (k < n_v - 1)
    kk = np.clip(k, 1, n_v - 2)
    gm, g0, gp = g[rows, kk - 1], g[rows, kk], g[rows, kk + 1]
    pos = (gm > 0) & (gp > 0) & (g0 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lm, l0, lp = np.log(np.where(pos, gm, 1)), np.log(np.where(pos, g0, 1)), np.log(np.where(pos, gp, 1))
        den_log = lm - 2 * l0 + lp
        den = gm - 2 * g0 + gp
        off = np.where(
            pos & (den_log < 0),
            0.5 * (lm - lp) / np.where(den_log < 0, den_log, -1),
            np.where(den < 0, 0.5 * (gm - gp) / np.where(den < 0, den, -1), 0.0),
        )
    return kk + np.clip(off, -0.5, 0.5), gmax, interior, np.where(pos, den_log, np.nan)


def np_initial_line(uu, vv, tol, n_seg=6):
    m = len(uu) // n_seg
    if m < 3:
        return wls_line(uu, vv, np.ones_like(uu))[0]
    med = np.column_stack(
        [np.median(uu[: m * n_seg].reshape(n_seg, m), axis=1), np.median(vv[: m * n_seg].reshape(n_seg, m), axis=1)]
    )
    i, j = np.triu_indices(len(med), 1)
    du = med[j, 0] - med[i, 0]
    good = du != 0
    if not np.any(good):
        return wls_line(uu, vv, np.ones_like(uu))[0]
    i, j, du = i[good], j[good], du[good]
    b = (med[j, 1] - med[i, 1]) / du
    a = med[i, 1] - b * med[i, 0]
    counts = (np.abs(vv[None, :] - (a[:, None] + b[:, None] * uu[None, :])) < tol).sum(axis=1)
    k = int(np.argmax(counts))
    return np.array([a[k], b[k]])


def np_irls(uu, vv, floor, tol0):
    beta = np_initial_line(uu, vv, tol0)
    w = np.ones_like(uu)
    sig = floor
    for it in range(8):
        w_old = w
        if it > 0:
            beta, _ = wls_line(uu, vv, w)
        r = vv - (beta[0] + beta[1] * uu)
        w, sig = tukey_weights(r, w, sig, it, floor)  # the live NumPy form (the circle fit's)
        if it > 2 and np.max(np.abs(w - w_old)) < 1e-3:
            break
    return beta, r, sig


def np_robust_line(u, v, ok, gsd):
    uu, vv = u[ok], v[ok]
    if len(uu) < 5:
        return None
    floor = 0.05 * gsd
    beta, r, sig = np_irls(uu, vv, floor, max(0.25 * gsd, 3 * floor))
    inl = np.abs(r) < max(3.0 * sig, 0.25 * gsd)
    if inl.sum() < 5:
        return None
    ui = uu[inl]
    beta, XtX_inv = wls_line(ui, vv[inl], np.ones(int(inl.sum())))
    r_in = vv[inl] - (beta[0] + beta[1] * ui)
    s2 = float(r_in @ r_in / max(inl.sum() - 2, 1))
    rho = neighbour_correlation(r_in)
    infl = (1 + rho) / (1 - rho)
    step = float(np.median(np.diff(ui))) if len(ui) > 1 else 1.0
    win = max(int(round(50.0 / max(step, 1e-6))), 1)
    sm = np.convolve(r_in, np.ones(win) / win, mode="valid") if len(r_in) >= win else np.array([np.mean(r_in)])
    noise2 = s2 * infl / min(win, len(r_in))
    return {
        "beta": beta,
        "cov": s2 * infl * XtX_inv,
        "rms": float(np.sqrt(np.mean(r_in**2))),
        "straight": float(np.max(np.abs(sm))),
        "wander": float(np.sqrt(np.mean(sm**2))),
        "wander_excess": float(np.sqrt(max(float(np.mean(sm**2)) - noise2, 0.0))),
        "inliers": np.nonzero(ok)[0][inl],
        "n": int(inl.sum()),
        "off_line": off_line_stretch(r[~inl], np.nonzero(~inl)[0], len(uu), sig),
    }
