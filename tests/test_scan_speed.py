"""Issue 15: the analysis pass's shortcuts change none of its results.

:class:`videoloop.scan.Analyser` finds a windowed frame's box inside the
window (the zeros outside are never subject) and keeps the box of the alpha
it pushed into the temporal filter when the filter hands that alpha back
unchanged. Checked against finding every box again on the whole frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from samples.footage import make_footage
from samples.synthetic import WalkerSpec, render_walker
from videoloop.matte import MatteConfig, fit_matte
from videoloop.scan import Analyser, ScanConfig
from videoloop.track import box_from_alpha


class _Plain(Analyser):
    """Every box found again on the whole frame's alpha; counts the alphas the filter changed."""

    changed = 0
    windowed = 0

    def _alpha(self, frame):
        window = self.window
        alpha, box, area = super()._alpha(frame)
        self.windowed += window is not None and self.since_full > 1
        assert (box, area) == box_from_alpha(alpha, threshold=self.threshold)
        return alpha, box, area

    def _result(self, frame, alpha, glance, raw=None, box=None, area=0):
        self.changed += alpha is not raw
        return super()._result(frame, alpha, glance)


@pytest.fixture(scope="module")
def clips():
    """The blink class (a difference matte whose frames the filter fills) and a walker on green
    (a chroma matte, mostly windowed)."""
    blink = make_footage("blink", n_frames=40)
    spec = WalkerSpec(width=320, height=180, n_frames=40, period_frames=16, mode="in_place", start_x_frac=0.5)
    walker = render_walker(spec)
    return {
        name: (c.frames, fit_matte(c.frames[::2], MatteConfig()))
        for name, c in (("blink", blink), ("walker", walker))
    }


def _run(cls, model, frames, threshold):
    an = cls(model, 0.5, alpha_threshold=threshold, config=ScanConfig())
    out = []
    for f in frames:
        out += an.feed(f)
    return out + an.finish(), an


@pytest.mark.parametrize("name", ["blink", "walker"])
@pytest.mark.parametrize("threshold", [0.3, 0.0, -0.1])
def test_the_shortcuts_give_the_plain_results(clips, name, threshold):
    frames, model = clips[name]
    fast, _ = _run(Analyser, model, frames, threshold)
    plain, an = _run(_Plain, model, frames, threshold)
    assert len(fast) == len(plain) == len(frames)
    for a, b in zip(fast, plain):
        assert a[0] == b[0] and a[1] == b[1]
        assert (a[2] is None) == (b[2] is None)
        if a[2] is not None:
            assert np.array_equal(a[2], b[2])
        assert a[3] == b[3] or (np.isnan(a[3]) and np.isnan(b[3]))
        assert np.array_equal(a[4], b[4])
    # both paths ran: windowed frames; alphas the filter filled and alphas it left alone
    if name == "blink":
        assert an.changed >= 1
    elif threshold >= 0:  # (below 0 the box is the frame: no window)
        assert an.windowed >= 20
    assert an.changed <= len(frames) - 10
