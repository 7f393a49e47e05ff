"""Sample clips with known answers and the code that makes them.

:mod:`samples.synthetic` renders deterministic synthetic walkers (exact
period, ground-truth alpha, clean plate); :mod:`samples.make_samples` writes
the committed sample clips of this folder (see ``samples/README.md``).
"""

from .synthetic import (
    SCREEN_RGB,
    SyntheticClip,
    WalkerFrame,
    WalkerGeometry,
    WalkerSpec,
    iter_walker,
    render_background,
    render_nonperiodic,
    render_walker,
    walker_geometry,
)

__all__ = [
    "SCREEN_RGB",
    "SyntheticClip",
    "WalkerFrame",
    "WalkerGeometry",
    "WalkerSpec",
    "iter_walker",
    "render_background",
    "render_nonperiodic",
    "render_walker",
    "walker_geometry",
]
