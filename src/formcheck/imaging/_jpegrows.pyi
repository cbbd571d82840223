# Types of the row-by-row JPEG decoder (_jpegrows.pyx); the docstrings are there.
import numpy as np
from numpy.typing import NDArray

class RowDecoder:
    out: NDArray[np.uint8]
    error: str | None
    def __init__(self, data: bytes, width: int, height: int) -> None: ...
    def run(self) -> bool: ...
    @property
    def rows_done(self) -> int: ...
