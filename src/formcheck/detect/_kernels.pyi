# Types of the compiled core (_kernels.pyx); the docstrings are there.
import numpy as np
from numpy.typing import NDArray

def median(x: NDArray[np.float64]) -> float: ...
def band_steps(
    C: NDArray[np.float32],
    D: NDArray[np.float32],
    B: NDArray[np.float64],
    t_rows: NDArray[np.float64],
    a: float,
    bi: NDArray[np.float64],
    bo: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def window_grid(
    pe0: NDArray[np.float64], pe1: NDArray[np.float64], w: NDArray[np.float32]
) -> tuple[NDArray[np.float32], NDArray[np.float32]]: ...
def edge_peaks(
    gx: NDArray[np.float32], gy: NDArray[np.float32], nrm: NDArray[np.float64], sign: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]: ...
def tukey_irls(
    u: NDArray[np.float64], v: NDArray[np.float64], floor_: float, tol0: float, n_iter: int = 8
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]: ...
def column_peaks(G: NDArray[np.float32], thr: float, k: int = 8) -> tuple[NDArray[np.float64], NDArray[np.intp]]: ...
def hough_lines(
    uu: NDArray[np.float64],
    v_pt: NDArray[np.float64],
    slopes: NDArray[np.float64],
    V0: float,
    dv: float,
    nb: int,
    min_votes: float,
    n_max: int,
    gap: int,
) -> NDArray[np.float64]: ...
def line_fit(
    u: NDArray[np.float64], v: NDArray[np.float64], gsd: float
) -> (
    tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        float,
        float,
        float,
        float,
        NDArray[np.bool_],
        NDArray[np.float64],
        float,
    ]
    | None
): ...
