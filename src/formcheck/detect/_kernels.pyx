# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled inner loops of the guided detector.

Each kernel is a pure function of arrays that does, element by element, what the NumPy it
replaced did over whole arrays, without the temporaries: the same formulas, the same float32
and float64 roundings where they matter (the band steps are bit-identical to their NumPy form;
the others agree to the last bits of a sum's order). The NumPy forms are kept as the oracles of
``tests/detect/test_kernels.py``.

Built by ``pip install`` (Cython, a C compiler and the Python headers; see ``setup.py``), so a
fresh process loads them with the module: no start-up cost.
"""

import numpy as np

from libc.math cimport INFINITY, NAN, fabs, log, floor, rint, sqrt
from libc.stdlib cimport malloc, free


cdef void* _alloc(Py_ssize_t n_bytes) except NULL:
    """malloc that raises MemoryError instead of returning NULL."""
    cdef void* p = malloc(n_bytes if n_bytes > 0 else 1)
    if p == NULL:
        raise MemoryError()
    return p


# ------------------------------------------------------------------ order statistics
cdef void _kth2(double* a, double* b, Py_ssize_t n, Py_ssize_t k, double* out) noexcept nogil:
    """``out[0]``, ``out[1]``: the k-th and (k+1)-th smallest of a[0:n] (0 <= k < n; ``out[1]`` is
    INFINITY when k = n - 1), exactly; a and b (n each) are scratch, overwritten.

    Three-way partitions about the median of three, without branches on the data (each value is
    stored on both sides of the buffer, and only its side's count moves), then an insertion sort of
    the last few. The smallest value left out above the part kept (the last pivot gone below)
    is the (k+1)-th when the k-th ends the part."""
    cdef Py_ssize_t i, j, nl, ng
    cdef double pivot, x, p0, p1, p2, tmp, upper = INFINITY
    cdef double* src = a
    cdef double* dst = b
    cdef double* sw
    while n > 12:
        p0 = src[0]
        p1 = src[n >> 1]
        p2 = src[n - 1]
        if p0 > p1:
            tmp = p0; p0 = p1; p1 = tmp
        if p1 > p2:
            p1 = p2
            if p0 > p1:
                p1 = p0
        pivot = p1
        nl = 0
        ng = n - 1
        for i in range(n):
            x = src[i]
            dst[nl] = x
            nl += x < pivot
            dst[ng] = x
            ng -= x > pivot
        # dst[0:nl] < pivot < dst[ng + 1:n]; the nl..ng between stand for the pivot's equals
        if k < nl:
            upper = pivot
            n = nl
            sw = src; src = dst; dst = sw
        elif k <= ng:
            out[0] = pivot
            if k < ng:
                out[1] = pivot
            else:
                for i in range(ng + 1, n):
                    if dst[i] < upper:
                        upper = dst[i]
                out[1] = upper
            return
        else:
            k -= ng + 1
            n -= ng + 1
            sw = src; src = dst + ng + 1; dst = sw
    for i in range(1, n):
        x = src[i]
        j = i - 1
        while j >= 0 and src[j] > x:
            src[j + 1] = src[j]
            j -= 1
        src[j + 1] = x
    out[0] = src[k]
    out[1] = src[k + 1] if k + 1 < n else upper


cdef double _median(double* a, double* b, Py_ssize_t n) noexcept nogil:
    """np.median of a[0:n] (n >= 1, no NaN; a and b, n each, are scratch, overwritten): the middle
    value, or the mean of the two middle ones."""
    cdef double o[2]
    if n & 1:
        _kth2(a, b, n, n >> 1, o)
        return o[0]
    _kth2(a, b, n, (n >> 1) - 1, o)
    return (o[0] + o[1]) / 2.0


def median(const double[::1] x):
    """np.median of a 1-D float64 array: NaN when it is empty or holds a NaN."""
    cdef Py_ssize_t n = x.shape[0]
    if n == 0:
        return NAN
    cdef double* buf = <double*> _alloc(2 * n * sizeof(double))
    cdef Py_ssize_t i
    for i in range(n):
        if x[i] != x[i]:
            free(buf)
            return NAN
        buf[i] = x[i]
    cdef double m = _median(buf, buf + n, n)
    free(buf)
    return m


# ------------------------------------------------------------------ band steps (coarse)
cdef inline double _integral_d(const float* C, const float* D, Py_ssize_t ncol, double ymax,
                               double x, Py_ssize_t col) noexcept nogil:
    """BandSums._integral at a float64 row position: the integral of a column from its first
    row's lower edge to row x."""
    cdef double y = x + 0.5
    if y < 0.0:
        y = 0.0
    if y > ymax:
        y = ymax
    cdef Py_ssize_t i0 = <Py_ssize_t> y
    cdef Py_ssize_t k = i0 * ncol + col
    return <double> C[k] + (y - <double> i0) * <double> D[k]


cdef inline double _integral_f(const float* C, const float* D, Py_ssize_t ncol, float ymax,
                               float x, Py_ssize_t col) noexcept nogil:
    """The same at a float32 row position (NumPy keeps float32 there)."""
    cdef float y = x + <float> 0.5
    if y < <float> 0.0:
        y = 0.0
    if y > ymax:
        y = ymax
    cdef Py_ssize_t i0 = <Py_ssize_t> y
    cdef Py_ssize_t k = i0 * ncol + col
    return <double> C[k] + (<double> y - <double> i0) * <double> D[k]


def band_steps(const float[:, ::1] C, const float[:, ::1] D, const double[:, ::1] B,
               const double[::1] t_rows, double a, const double[::1] bi, const double[::1] bo):
    """Median steps across lines of a band, and the columns' agreement (``BandSums.steps``).

    Parameters
    ----------
    C, D : ndarray, shape (nv + 1, Nu), float32
        Cumulative sums of the band's rows (row 0 zero) and the rise to the next row (last row 0).
    B : ndarray, shape (n_l, Nu), float64
        Row position of each line in each column.
    t_rows : ndarray, shape (n_t,), float64
        Offsets from the lines, rows.
    a : float
        The windows' near end, rows.
    bi, bo : ndarray, shape (n_t,), float64
        The windows' far ends before and beyond, rows.

    Returns
    -------
    m, agree : ndarray, shape (n_l, n_t), float64
        Median step (NaN where a window leaves the band) and the fraction of columns agreeing
        with it (same sign, at least half the size; 0 there).
    """
    cdef Py_ssize_t n_l = B.shape[0], nu = B.shape[1], n_t = t_rows.shape[0]
    cdef Py_ssize_t nv = C.shape[0] - 1
    if C.shape[1] != nu or D.shape[0] != C.shape[0] or D.shape[1] != nu:
        raise ValueError("band_steps: C, D and B must have the same columns")
    if bi.shape[0] != n_t or bo.shape[0] != n_t:
        raise ValueError("band_steps: t_rows, bi and bo must have the same length")
    if nv < 1:
        raise ValueError("band_steps: a band needs at least one row")
    m_arr = np.full((n_l, n_t), np.nan)
    g_arr = np.zeros((n_l, n_t))
    cdef double[:, ::1] m = m_arr
    cdef double[:, ::1] agree = g_arr
    if nu == 0 or n_l == 0 or n_t == 0:
        return m_arr, g_arr
    cdef const float* Cp = &C[0, 0]
    cdef const float* Dp = &D[0, 0]
    cdef double ymax_d = <double> nv - 1e-3
    cdef float ymax_f = <float> (<double> nv - 1e-3)
    cdef float af = <float> a
    cdef double lim = <double> nv - 0.5
    cdef double* d = <double*> _alloc(nu * sizeof(double))
    cdef double* s = <double*> _alloc(2 * nu * sizeof(double))
    cdef Py_ssize_t i, k, c, n_ok
    cdef float p
    cdef double lo0, hi1, hi, lo, med, den_o, den_i, sm
    cdef bint ok
    with nogil:
        for i in range(n_l):
            for k in range(n_t):
                ok = True
                den_o = bo[k] - a
                den_i = bi[k] - a
                for c in range(nu):
                    p = <float> (B[i, c] + t_rows[k])
                    lo0 = <double> p - bi[k]
                    hi1 = <double> p + bo[k]
                    if not (lo0 >= -0.5 and hi1 <= lim):  # NaN too
                        ok = False
                        break
                    hi = (_integral_d(Cp, Dp, nu, ymax_d, hi1, c)
                          - _integral_f(Cp, Dp, nu, ymax_f, p + af, c)) / den_o
                    lo = (_integral_f(Cp, Dp, nu, ymax_f, p - af, c)
                          - _integral_d(Cp, Dp, nu, ymax_d, lo0, c)) / den_i
                    d[c] = hi - lo
                if not ok:
                    continue
                for c in range(nu):
                    s[c] = d[c]
                med = _median(s, s + nu, nu)
                m[i, k] = med
                sm = (med > 0) - (med < 0)
                n_ok = 0
                for c in range(nu):
                    if ((d[c] > 0) - (d[c] < 0)) == sm and fabs(d[c]) >= 0.5 * fabs(med):
                        n_ok += 1
                agree[i, k] = <double> n_ok / <double> nu
    free(d)
    free(s)
    return m_arr, g_arr


# ------------------------------------------------------------------ fine edge points
def window_grid(const double[:, ::1] pe0, const double[:, ::1] pe1, const float[::1] w):
    """Pixel positions of a fine window: from end ``pe0`` to end ``pe1`` of each column at weights
    ``w``, in float32 as NumPy computed them.

    Parameters
    ----------
    pe0, pe1 : ndarray, shape (n_u, 2), float64
        The window's ends in each column, pixels.
    w : ndarray, shape (n_v,), float32
        Weights along the window, 0 at ``pe0`` and 1 at ``pe1``.

    Returns
    -------
    x, y : ndarray, shape (n_u, n_v), float32
    """
    cdef Py_ssize_t n_u = pe0.shape[0], n_v = w.shape[0], i, j
    if pe1.shape[0] != n_u or pe0.shape[1] != 2 or pe1.shape[1] != 2:
        raise ValueError("window_grid: pe0 and pe1 must both be (n_u, 2)")
    x_arr = np.empty((n_u, n_v), np.float32)
    y_arr = np.empty((n_u, n_v), np.float32)
    cdef float[:, ::1] x = x_arr
    cdef float[:, ::1] y = y_arr
    cdef float x0, y0, x1, y1, wj, vj
    with nogil:
        for i in range(n_u):
            x0 = <float> pe0[i, 0]
            y0 = <float> pe0[i, 1]
            x1 = <float> pe1[i, 0]
            y1 = <float> pe1[i, 1]
            for j in range(n_v):
                wj = w[j]
                vj = <float> 1.0 - wj
                x[i, j] = x0 * vj + x1 * wj
                y[i, j] = y0 * vj + y1 * wj
    return x_arr, y_arr


def edge_peaks(const float[:, ::1] gx, const float[:, ::1] gy, const double[:, ::1] nrm, const double[::1] sign):
    """The strongest derivative across each column of a fine window, refined by a parabola through
    the log of the three samples around it (through the samples themselves where one is not
    positive): exact for a Gaussian-blurred step.

    Parameters
    ----------
    gx, gy : ndarray, shape (n_u, n_v), float32
        The image gradient sampled along each column's window, grey levels per pixel.
    nrm : ndarray, shape (n_u, 2), float64
        Each column's unit direction across the edge, pixels.
    sign : ndarray, shape (n_u,), float64
        Each column's edge sign (+1, -1; 0: no edge expected): the derivative is taken times it.

    Returns
    -------
    pos, gmax : ndarray, shape (n_u,), float64
        The peak's position in samples (0 .. n_v - 1) and the derivative there.
    interior : ndarray, shape (n_u,), bool
        Whether the peak lies inside the window, not on its end samples.
    d2 : ndarray, shape (n_u,), float64
        The second difference of the logs about the peak (NaN where a sample is not positive): the
        edge's blur, in samples, is ``1 / sqrt(-d2)``.
    """
    cdef Py_ssize_t n_u = gx.shape[0], n_v = gx.shape[1], i, j, k, kk
    if gy.shape[0] != n_u or gy.shape[1] != n_v or n_v < 1:
        raise ValueError("edge_peaks: gx and gy must be of one shape, windows of at least one sample")
    if nrm.shape[0] != n_u or nrm.shape[1] != 2 or sign.shape[0] != n_u:
        raise ValueError("edge_peaks: nrm and sign need one row per column")
    pos_arr = np.zeros(n_u)
    gmax_arr = np.zeros(n_u)
    d2_arr = np.full(n_u, np.nan)
    int_arr = np.zeros(n_u, np.uint8)
    cdef double[::1] pos = pos_arr
    cdef double[::1] gmax = gmax_arr
    cdef double[::1] d2 = d2_arr
    cdef unsigned char[::1] interior = int_arr
    cdef double nx, ny, s, g, best, gm, g0, gp, lm, l0, lp, den_log, den, off
    with nogil:
        for i in range(n_u):
            nx = nrm[i, 0]
            ny = nrm[i, 1]
            s = sign[i]
            k = 0
            best = 0.0
            for j in range(n_v):
                g = s * (gx[i, j] * nx + gy[i, j] * ny)
                if g != g:
                    g = 0.0
                if j == 0 or g > best:
                    best = g
                    k = j
            gmax[i] = best
            interior[i] = 0 < k < n_v - 1
            if n_v < 3:  # no sample either side of the peak: no position, never interior
                pos[i] = k
                continue
            kk = k
            if kk < 1:
                kk = 1
            if kk > n_v - 2:
                kk = n_v - 2
            gm = s * (gx[i, kk - 1] * nx + gy[i, kk - 1] * ny)
            g0 = s * (gx[i, kk] * nx + gy[i, kk] * ny)
            gp = s * (gx[i, kk + 1] * nx + gy[i, kk + 1] * ny)
            if gm != gm:
                gm = 0.0
            if g0 != g0:
                g0 = 0.0
            if gp != gp:
                gp = 0.0
            off = 0.0
            den = gm - 2 * g0 + gp
            if gm > 0 and g0 > 0 and gp > 0:
                lm = log(gm)
                l0 = log(g0)
                lp = log(gp)
                den_log = lm - 2 * l0 + lp
                d2[i] = den_log
                if den_log < 0:
                    off = 0.5 * (lm - lp) / den_log
                elif den < 0:
                    off = 0.5 * (gm - gp) / den
            elif den < 0:
                off = 0.5 * (gm - gp) / den
            if off < -0.5:
                off = -0.5
            if off > 0.5:
                off = 0.5
            pos[i] = kk + off
    return pos_arr, gmax_arr, int_arr.view(bool), d2_arr


# ------------------------------------------------------------------ robust line fit
cdef void _wls(const double* x, const double* y, const double* w, Py_ssize_t n,
               double* a, double* b) noexcept nogil:
    """Weighted least-squares line y = a + b·x (:func:`formcheck.detect.linefit.wls_line`'s estimate,
    summed in order)."""
    cdef double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, det
    cdef Py_ssize_t i
    for i in range(n):
        sw += w[i]
        sx += w[i] * x[i]
        sy += w[i] * y[i]
        sxx += w[i] * x[i] * x[i]
        sxy += w[i] * x[i] * y[i]
    det = sw * sxx - sx * sx
    b[0] = (sw * sxy - sx * sy) / det
    a[0] = (sy - b[0] * sx) / sw


cdef void _initial_line(const double* u, const double* v, Py_ssize_t n, double tol, double* buf,
                        double* a, double* b) noexcept nogil:
    """A starting line that follows the majority of the points, not a compromise between two
    stretches: through the medians of two of six stretches of the side, the pair whose line has the
    most points within ``tol`` (the first such pair; ``np_initial_line`` in the tests)."""
    cdef Py_ssize_t n_seg = 6, m = n // n_seg, q, i, j, r, cnt, best = -1
    cdef double mu[6]
    cdef double mv[6]
    cdef double du, bb, aa
    cdef double* ones
    if m < 3:
        ones = buf
        for i in range(n):
            ones[i] = 1.0
        _wls(u, v, ones, n, a, b)
        return
    for q in range(n_seg):
        for i in range(m):
            buf[i] = u[q * m + i]
        mu[q] = _median(buf, buf + m, m)
        for i in range(m):
            buf[i] = v[q * m + i]
        mv[q] = _median(buf, buf + m, m)
    for i in range(n_seg):
        for j in range(i + 1, n_seg):
            du = mu[j] - mu[i]
            if du == 0:
                continue
            bb = (mv[j] - mv[i]) / du
            aa = mv[i] - bb * mu[i]
            cnt = 0
            for r in range(n):
                if fabs(v[r] - (aa + bb * u[r])) < tol:
                    cnt += 1
            if cnt > best:
                best = cnt
                a[0] = aa
                b[0] = bb
    if best < 0:
        ones = buf
        for i in range(n):
            ones[i] = 1.0
        _wls(u, v, ones, n, a, b)


def tukey_irls(const double[::1] u, const double[::1] v, double floor_, double tol0, int n_iter=8):
    """The iterations of :func:`formcheck.detect.linefit.robust_line`: a starting line through the majority of the
    points, then Tukey's biweight (c = 4.685 scales), the scale re-estimated in the first three
    iterations only, until the weights settle.

    Parameters
    ----------
    u, v : ndarray, shape (n,), float64
        The points (n >= 1), mm.
    floor_ : float
        The least scale, mm.
    tol0 : float
        The starting line's band, mm.
    n_iter : int
        At most this many iterations (0: the starting line).

    Returns
    -------
    beta : ndarray, shape (2,)
        The line's intercept and slope.
    r : ndarray, shape (n,)
        Residuals about the last line the weights were computed from.
    sig : float
        The scale.
    """
    cdef Py_ssize_t n = u.shape[0], i, m_w, it
    if v.shape[0] != n or n < 1:
        raise ValueError("tukey_irls: u and v must be of one length, at least 1")
    r_arr = np.empty(n)
    cdef double[::1] r = r_arr
    cdef double* w = <double*> _alloc(n * sizeof(double))
    cdef double* w_old = <double*> _alloc(n * sizeof(double))
    cdef double* buf = <double*> _alloc(2 * n * sizeof(double))
    cdef double a = 0, b = 0, sig = floor_, c, q, dw, mx
    with nogil:
        _initial_line(&u[0], &v[0], n, tol0, buf, &a, &b)
        for i in range(n):
            w[i] = 1.0
            r[i] = v[i] - (a + b * u[i])
        for it in range(n_iter):
            for i in range(n):
                w_old[i] = w[i]
            if it > 0:
                _wls(&u[0], &v[0], w, n, &a, &b)
            for i in range(n):
                r[i] = v[i] - (a + b * u[i])
            if it < 3:
                m_w = 0
                for i in range(n):
                    if w[i] > 0:
                        m_w += 1
                if m_w > 5:
                    m_w = 0
                    for i in range(n):
                        if w[i] > 0:
                            buf[m_w] = fabs(r[i])
                            m_w += 1
                else:
                    for i in range(n):
                        buf[i] = fabs(r[i])
                    m_w = n
                sig = 1.4826 * _median(buf, buf + n, m_w)
                if sig < floor_:
                    sig = floor_
            c = 4.685 * sig
            mx = 0.0
            for i in range(n):
                if fabs(r[i]) < c:
                    q = r[i] / c
                    w[i] = (1 - q * q) * (1 - q * q)
                else:
                    w[i] = 0.0
                dw = fabs(w[i] - w_old[i])
                if dw > mx:
                    mx = dw
            if it > 2 and mx < 1e-3:
                break
    free(w)
    free(w_old)
    free(buf)
    return np.array([a, b]), r_arr, sig


# ------------------------------------------------------------------ straight lines in a band (coarse)
def column_peaks(const float[:, ::1] G, double thr, int k=8):
    """The ``k`` strongest local maxima of |G| per column above ``thr``, and any as strong as the
    k-th (log light comes in steps of the codes: ties are common, and which of them to drop is not a
    question the image answers), each refined by a parabola through its three samples.

    Parameters
    ----------
    G : ndarray, shape (n, Nu), float32
        A band's derivative across the side, row by row.

    Returns
    -------
    row : ndarray, shape (m,), float64
        Each peak's row (0 .. n - 1, sub-row), column by column, strongest first.
    col : ndarray, shape (m,), intp
    """
    cdef Py_ssize_t n = G.shape[0], nu = G.shape[1], c, r, q, j, m = 0, best, n_keep
    cdef float am, a0, ap, den, off
    cdef float thr_f = <float> thr  # compared in float32, as NumPy did
    if n < 3 or k < 1:
        return np.zeros(0), np.zeros(0, np.intp)
    row_arr = np.empty(nu * n)
    col_arr = np.empty(nu * n, np.intp)
    cdef double[::1] row = row_arr
    cdef Py_ssize_t[::1] col = col_arr
    cdef Py_ssize_t* cand = <Py_ssize_t*> _alloc(n * sizeof(Py_ssize_t))
    cdef float* val = <float*> _alloc(n * sizeof(float))
    with nogil:
        for c in range(nu):
            q = 0
            for r in range(1, n - 1):
                am = fabs(G[r - 1, c])
                a0 = fabs(G[r, c])
                ap = fabs(G[r + 1, c])
                if am < a0 and ap <= a0 and thr_f < a0:
                    cand[q] = r
                    val[q] = a0
                    q += 1
            # the strongest first (selection by repeated maximum, stable: k is small), while there are
            # fewer than k or they tie with the k-th
            n_keep = 0
            for j in range(q):
                if j >= k and val[j - 1] != val[k - 1]:
                    break
                best = j
                for r in range(j + 1, q):
                    if val[r] > val[best]:
                        best = r
                if j >= k and val[best] != val[k - 1]:
                    break
                if best != j:
                    val[j], val[best] = val[best], val[j]
                    cand[j], cand[best] = cand[best], cand[j]
                n_keep += 1
            for j in range(n_keep):
                r = cand[j]
                am = fabs(G[r - 1, c])
                a0 = fabs(G[r, c])
                ap = fabs(G[r + 1, c])
                den = am - (a0 + a0) + ap  # float32, as NumPy (Cython would make 2 * a0 a double)
                off = <float> 0.5 * (am - ap) / den if den < 0 else <float> 0.0
                if off < -0.5:
                    off = -0.5
                if off > 0.5:
                    off = 0.5
                row[m] = <double> r + <double> off
                col[m] = c
                m += 1
    free(cand)
    free(val)
    return row_arr[:m].copy(), col_arr[:m].copy()


cdef inline void _row_max(double[:, ::1] box, Py_ssize_t j, Py_ssize_t nb, double* rowmax,
                          Py_ssize_t* rowarg) noexcept nogil:
    """The largest cell of row j of box, and where it is (the first of equals)."""
    cdef Py_ssize_t b, k = 0
    cdef double mx = box[j, 0]
    for b in range(1, nb):
        if box[j, b] > mx:
            mx = box[j, b]
            k = b
    rowmax[j] = mx
    rowarg[j] = k


def hough_lines(const double[::1] uu, const double[::1] v_pt, const double[::1] slopes, double V0, double dv,
                Py_ssize_t nb, double min_votes, int n_max, Py_ssize_t gap):
    """Straight lines through points by a Hough vote over slope and offset (``coarse._lines``).

    Each point votes in every slope's row at the bin of its offset ``v - u·slope``; the votes are
    summed over three neighbouring bins; the strongest cell gives a line, refitted (least squares)
    to the points within two bins of it, and clears the bins within ``gap`` of its offset for the
    next.

    Parameters
    ----------
    uu, v_pt : ndarray, shape (m,), float64
        The points: along the side from its centre, and across it (mm).
    slopes : ndarray, shape (n_s,), float64
    V0, dv : float
        The first bin's lower edge and the bins' width (mm); ``nb`` bins.
    min_votes : float
        A line needs this many votes.

    Returns
    -------
    ndarray, shape (n_lines, 3)
        Offset at u = 0 (mm), slope and votes of each line, strongest first.
    """
    cdef Py_ssize_t m = uu.shape[0], n_s = slopes.shape[0], i, j, b, jb, bb, lo, hi, q
    if v_pt.shape[0] != m:
        raise ValueError("hough_lines: uu and v_pt must be of one length")
    if n_s == 0 or nb <= 0 or n_max <= 0:
        return np.zeros((0, 3))
    acc_arr = np.zeros((n_s, nb))
    box_arr = np.zeros((n_s, nb))
    out_arr = np.zeros((n_max, 3))
    cdef double[:, ::1] acc = acc_arr
    cdef double[:, ::1] box = box_arr
    cdef double[:, ::1] out = out_arr
    cdef double off, votes, v0, a, sl, umin = 0.0, umax = 0.0
    cdef Py_ssize_t n_out = 0, n_near
    cdef double* rowmax = <double*> _alloc(n_s * sizeof(double))
    cdef Py_ssize_t* rowarg = <Py_ssize_t*> _alloc(n_s * sizeof(Py_ssize_t))
    cdef double* xs = <double*> _alloc((m + 1) * sizeof(double))
    cdef double* ys = <double*> _alloc((m + 1) * sizeof(double))
    cdef double* ws = <double*> _alloc((m + 1) * sizeof(double))
    with nogil:
        for j in range(n_s):
            for i in range(m):
                off = v_pt[i] - uu[i] * slopes[j]
                b = <Py_ssize_t> floor((off - V0) / dv)
                if 0 <= b < nb:
                    acc[j, b] += 1.0
        for j in range(n_s):
            for b in range(nb):
                box[j, b] = acc[j, b] + (acc[j, b - 1] if b > 0 else 0.0) + (acc[j, b + 1] if b + 1 < nb else 0.0)
        for j in range(n_s):  # each slope's strongest cell (the first of equals)
            _row_max(box, j, nb, rowmax, rowarg)
        for q in range(n_max):
            # the strongest cell, the first of equals in row-major order (np.argmax's)
            jb = 0
            for j in range(1, n_s):
                if rowmax[j] > rowmax[jb]:
                    jb = j
            bb = rowarg[jb]
            votes = rowmax[jb]
            if votes < min_votes:
                break
            v0 = V0 + (bb + 0.5) * dv
            n_near = 0
            for i in range(m):
                if fabs(v_pt[i] - (v0 + uu[i] * slopes[jb])) < 2.0 * dv:
                    xs[n_near] = uu[i]
                    ys[n_near] = v_pt[i]
                    ws[n_near] = 1.0
                    if n_near == 0 or uu[i] < umin:
                        umin = uu[i]
                    if n_near == 0 or uu[i] > umax:
                        umax = uu[i]
                    n_near += 1
            if n_near >= 3 and umax > umin:
                _wls(xs, ys, ws, n_near, &a, &sl)
            else:
                a = v0
                sl = slopes[jb]
            lo = bb - gap if bb > gap else 0
            hi = bb + gap + 1 if bb + gap + 1 < nb else nb
            for j in range(n_s):
                for b in range(lo, hi):
                    box[j, b] = -1.0
                if lo <= rowarg[j] < hi:  # its strongest cell was cleared: look again
                    _row_max(box, j, nb, rowmax, rowarg)
            out[n_out, 0] = a
            out[n_out, 1] = sl
            out[n_out, 2] = votes
            n_out += 1
    free(xs)
    free(ys)
    free(ws)
    free(rowmax)
    free(rowarg)
    return out_arr[:n_out].copy()


# ------------------------------------------------------------------ the robust fit's result
def line_fit(const double[::1] u, const double[::1] v, double gsd):
    """``linefit.robust_line`` on points that are all to be used: the Tukey iterations
    (:func:`tukey_irls`), the inliers (within 3 scales, at least a quarter pixel) refitted by least
    squares, and what the residuals say of the edge.

    Parameters
    ----------
    u, v : ndarray, shape (n,), float64
        The points along the side and across it, mm, in order along it (n >= 5).
    gsd : float
        Ground sampling distance, mm per pixel.

    Returns
    -------
    None when fewer than 5 points are inliers, else a tuple:
    ``beta`` (2,) (intercept, slope), ``cov`` (2, 2) of them (the inliers' residual variance,
    inflated by (1 + ρ)/(1 − ρ) for the correlation ρ of neighbouring residuals, times (XᵀX)⁻¹),
    ``rms``, ``straight`` (largest excursion of the residuals averaged over about 50 mm),
    ``wander`` (their RMS), ``wander_excess`` (beyond what the points' noise leaves in it), the
    inlier mask (n,), the residuals about the iterations' line (n,), and the scale ``sig`` (mm).
    """
    cdef Py_ssize_t n = u.shape[0], i, n_in = 0, k, win, n_sm
    if v.shape[0] != n or n < 5:
        raise ValueError("line_fit: u and v must be of one length, at least 5")
    floor_ = 0.05 * gsd
    beta0, r_arr, sig = tukey_irls(u, v, floor_, max(0.25 * gsd, 3 * floor_))
    cdef double[::1] r = r_arr
    cdef double lim = max(3.0 * sig, 0.25 * gsd)
    inl_arr = np.zeros(n, np.uint8)
    cdef unsigned char[::1] inl = inl_arr
    for i in range(n):
        if fabs(r[i]) < lim:
            inl[i] = 1
            n_in += 1
    if n_in < 5:
        return None
    cdef double* ui = <double*> _alloc(n_in * sizeof(double))
    cdef double* vi = <double*> _alloc(n_in * sizeof(double))
    cdef double* ri = <double*> _alloc(n_in * sizeof(double))
    cdef double* scratch = <double*> _alloc(n_in * sizeof(double))
    cdef double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, det, a, b, s2, m0, m1, c00, c11, c01, rho, infl
    cdef double step, acc, sm, straight = 0, sm2 = 0, ss = 0, noise2
    k = 0
    for i in range(n):
        if inl[i]:
            ui[k] = u[i]
            vi[k] = v[i]
            k += 1
    with nogil:
        for i in range(n_in):  # least squares, unweighted, with (XᵀX)⁻¹
            sw += 1.0
            sx += ui[i]
            sy += vi[i]
            sxx += ui[i] * ui[i]
            sxy += ui[i] * vi[i]
        det = sw * sxx - sx * sx
        b = (sw * sxy - sx * sy) / det
        a = (sy - b * sx) / sw
        for i in range(n_in):
            ri[i] = vi[i] - (a + b * ui[i])
            ss += ri[i] * ri[i]
        s2 = ss / (n_in - 2)  # n_in >= 5
        # correlation of neighbouring residuals (linefit.neighbour_correlation)
        rho = 0.0
        if n_in > 10:
            m0 = 0
            m1 = 0
            for i in range(n_in - 1):
                m0 += ri[i]
                m1 += ri[i + 1]
            m0 /= n_in - 1
            m1 /= n_in - 1
            c00 = 0
            c11 = 0
            c01 = 0
            for i in range(n_in - 1):
                c00 += (ri[i] - m0) * (ri[i] - m0)
                c11 += (ri[i + 1] - m1) * (ri[i + 1] - m1)
                c01 += (ri[i] - m0) * (ri[i + 1] - m1)
            if c00 * c11 > 0:
                rho = c01 / sqrt(c00 * c11)
                if rho < 0.0:
                    rho = 0.0
                if rho > 0.95:
                    rho = 0.95
        infl = (1 + rho) / (1 - rho)
        # the residuals averaged over ~50 mm (a moving mean of win points)
        step = 1.0
        if n_in > 1:
            for i in range(n_in - 1):
                vi[i] = ui[i + 1] - ui[i]  # vi is free now: the steps along the side
            step = _median(vi, scratch, n_in - 1)
        win = <Py_ssize_t> rint(50.0 / (step if step > 1e-6 else 1e-6))
        if win < 1:
            win = 1
        if n_in >= win:
            n_sm = n_in - win + 1
            acc = 0
            for i in range(win):
                acc += ri[i]
            for k in range(n_sm):
                if k > 0:
                    acc += ri[k + win - 1] - ri[k - 1]
                sm = acc / win
                if fabs(sm) > straight:
                    straight = fabs(sm)
                sm2 += sm * sm
            sm2 /= n_sm
        else:
            acc = 0
            for i in range(n_in):
                acc += ri[i]
            sm = acc / n_in
            straight = fabs(sm)
            sm2 = sm * sm
        noise2 = s2 * infl / (win if win < n_in else n_in)
    free(ui)
    free(vi)
    free(ri)
    free(scratch)
    cov = (s2 * infl / det) * np.array([[sxx, -sx], [-sx, sw]])
    return (np.array([a, b]), cov, sqrt(ss / n_in), straight, sqrt(sm2), sqrt(max(sm2 - noise2, 0.0)),
            inl_arr.view(bool), r_arr, sig)
