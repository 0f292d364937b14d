"""Elementary functions whose results are the same bits in every process, wherever numpy puts its output.

numpy 1.26's SIMD loops (SVML, AVX-512) of arctan2, exp, log, power, tan, arcsin, arctan and the rest fall
back to the C library's scalar functions, which round differently in the last bit, when an input's memory
*span* (stride times length) reaches the output buffer. A strided view such as ``points[:, 0]`` spans up to
one stride past its last element, i.e. into the next heap block, so whether the fallback happens depends on
where malloc puts the output, that is on the heap's history: it differs from process to process. Measured:
a dataset sequence's camera yaw one ulp apart in about one run in thirty (rural-orbit-000100 of
plans/tiny.toml), its cameras.json no longer byte-identical. A contiguous input's span ends at its own last
element, short of any other block, so it always takes the SIMD loop. sin, cos, tanh, sqrt and hypot have no
such fallback in numpy 1.26 (measured); tests/test_same_bits.py holds the worlds and flights to this module.
"""

from __future__ import annotations

import numpy as np


def arctan2(y, x) -> np.ndarray:
    """np.arctan2 of contiguous copies of y and x (a no-op for inputs that already are)."""
    return np.arctan2(np.ascontiguousarray(y), np.ascontiguousarray(x))
