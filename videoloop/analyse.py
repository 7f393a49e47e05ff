"""One entry point for ``find`` on anything: a video, GIF or image sequence, or a BVH walk.

:func:`find_any` picks the engine by the source (BVH files: pose features,
:func:`videoloop.mocap.find.find_mocap_loop`; everything else:
:func:`videoloop.pipeline.find_loop`); :func:`find_to_folder` also writes
the loop folder and any further exports, atomically; :func:`no_loop_error`
is the one place that says why a result is not a good loop.
"""

from __future__ import annotations

from pathlib import Path

from .errors import BadOption, NoLoopFound
from .export.config import ExportConfig
from .export.loop_folder import write_loop_folder
from .inputs import is_bvh
from .pipeline import FindConfig, LoopResult, find_loop
from .report import Report
from .scan import Progress

__all__ = ["is_bvh", "find_any", "find_to_folder", "no_loop_error"]


def find_any(source, config: FindConfig | None = None, *, progress: Progress | None = None, joint_map=None):
    """The best seamless cycle of a clip or a BVH walk.

    Parameters
    ----------
    source : str or Path
    config : FindConfig, optional
    progress : callable(stage, done, total), optional
    joint_map : str or Path, optional
        BVH only: a JSON map from role to joint name for a skeleton no
        family names (see :func:`videoloop.mocap.skeletons.load_joint_map`).

    Returns
    -------
    LoopResult or MocapLoopResult
        Both have ``loop``, ``good``, ``selection``, ``loop_frames()`` and ``to_report()``.
    """
    config = FindConfig() if config is None else config
    if is_bvh(source):
        # imported here: the mocap package costs half a second of start-up (scipy)
        # that a video never needs
        from .mocap.find import find_mocap_loop
        from .mocap.skeletons import load_joint_map

        jm = None if joint_map is None else load_joint_map(joint_map)
        return find_mocap_loop(source, config.loop, filter_m=config.similarity.filter_m, joint_map=jm)
    if joint_map is not None:
        raise BadOption("--joint-map names the joints of a BVH skeleton; this source is not a BVH file")
    return find_loop(source, config, progress=progress)


def find_to_folder(
    source,
    dest,
    config: FindConfig | None = None,
    *,
    exports: ExportConfig | None = None,
    frames: bool = False,
    force: bool = False,
    progress: Progress | None = None,
    joint_map=None,
):
    """:func:`find_any`, then write the loop folder (and `exports` into it, for a good loop).

    ``frames``: also write ``frames/``, the loop's full-resolution RGBA crops
    (see :func:`~videoloop.export.loop_folder.write_loop_folder`).

    Returns
    -------
    result : LoopResult or MocapLoopResult
    report : Report
        As written to ``dest/report.json``; written also when the loop is not good.
    """
    result = find_any(source, config, progress=progress, joint_map=joint_map)
    after = None
    if exports is not None and exports.outputs and result.good:
        # imported here: export.run loads every writer (plate, PDF, movie, rotoscope kit,
        # splice), 0.1-0.15 s of CPU at start-up measured, that a find without --export never uses
        from .export.run import export_loop

        def after(loaded, folder):
            export_loop(
                loaded,
                folder,
                config=exports,
                model=result.matte if isinstance(result, LoopResult) else None,
                force=True,
                progress=progress,
            )

    report = write_loop_folder(result, Path(dest), frames=frames, force=force, progress=progress, after=after)
    return result, report


def no_loop_error(result, report: Report | None = None) -> NoLoopFound | None:
    """Why `result` is not a good loop (None when it is), with a hint when the frame edge is to blame."""
    if result.good:
        return None
    compound = getattr(result, "compound", None)
    if compound is not None:
        return NoLoopFound(compound.worst_seam_ratio, result.selection.max_seam, _edge_hint(result))
    worst = result.loop.seam_ratio if result.loop is not None else None
    return NoLoopFound(worst, result.selection.max_seam, result.selection.verdict + _edge_hint(result))


def _edge_hint(result) -> str:
    """A hint when a third of the frames or more are unusable because the subject touches the frame edge."""
    if not isinstance(result, LoopResult) or not result.track.reasons or result.matte.method == "none":
        return ""
    reasons = result.track.reasons
    edge = sum(r == "edge" for r in reasons)
    if edge * 3 <= len(reasons):
        return ""
    return (
        f" (the subject touches the frame edge in {edge} of {len(reasons)} frames; "
        "if the whole frame is the subject, as in many GIFs, use --matte none)"
    )
