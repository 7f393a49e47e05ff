"""Separating the subject from its background: one alpha matte per frame.

Two methods, picked automatically or by name:

- **chroma** keys out a coloured screen. The key colour is estimated from the
  frame borders over time (or given); alpha is a soft ramp on the distance
  to the key in a brightness-free chroma plane, so a shadow on the screen
  stays background; spill is removed from the subject's colours.
- **difference** compares each frame with a background: a clean plate, or
  the temporal median of the samples (the subject moves). A pixel darker
  than the background but of the same chromaticity is shadow.

Both then keep the subject's large connected pieces, fill small holes, and
discard the fringe where the screen ends (the thesis' initial margins).
``method='auto'`` picks chroma when the borders are a uniform saturated
colour and difference otherwise, and says so in :meth:`MatteModel.describe`.

Examples
--------
>>> import numpy as np
>>> from videoloop.matte import MatteConfig, fit_matte, matte_error
>>> frames = np.zeros((8, 60, 80, 3), np.uint8); frames[..., 2] = 220  # blue screen
>>> truth = np.zeros((8, 60, 80), np.float32)
>>> for k in range(8):
...     frames[k, 20:50, 5 + 8 * k: 15 + 8 * k] = (230, 200, 160)
...     truth[k, 20:50, 5 + 8 * k: 15 + 8 * k] = 1
>>> model = fit_matte(frames, MatteConfig())
>>> model.describe()['picked'].startswith('auto: borders are a uniform saturated blue')
True
>>> matte_error(model.alpha_batch(frames), truth).sad
0.0
"""

from .chroma import KeyEstimate, border_pixels, estimate_key
from .config import DEFAULT_TOLERANCES, MatteConfig, parse_key
from .metrics import MatteError, matte_error
from .model import MatteModel, fit_matte

__all__ = [
    "MatteConfig",
    "MatteModel",
    "fit_matte",
    "MatteError",
    "matte_error",
    "KeyEstimate",
    "estimate_key",
    "border_pixels",
    "parse_key",
    "DEFAULT_TOLERANCES",
]
