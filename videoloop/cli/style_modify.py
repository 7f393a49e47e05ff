"""``videoloop style modify``: procedural posture, motion-path and timing changes of a walk."""

from __future__ import annotations

import json
import re
from pathlib import Path

import click

from ..errors import InputUnreadable
from ..fsutil import check_writable_target
from ..mocap import find_body, read_bvh, write_bvh
from ..mocap.skeletons import load_joint_map
from ..style.modify import (
    MODIFICATIONS,
    POSTURE_PRESETS,
    RECIPES,
    ModifyConfig,
    TimingConfig,
    band_edges,
    band_gains,
    mean_key_pose,
    pose_at,
    posture_difference,
)
from ..style.modify import modify as modify_walk
from ..style.modify import recipe_config as _recipe
from .options import force_option, json_option, quiet_option

__all__ = ["modify"]

_POSE = re.compile(r"(?P<path>.+):(?P<frame>-?\d+|mean)(?:=(?P<scale>[-+]?\d*\.?\d+))?", re.IGNORECASE)


def _scale(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a number", param_hint=what) from None
    if v != v or abs(v) == float("inf"):
        raise click.BadParameter(f"{text!r} must be finite", param_hint=what)
    return v


def _bands(ctx, param, value):
    if value is None:
        return None
    m = re.fullmatch(r"\s*(\d*\.?\d+)\s*-\s*(\d*\.?\d+)\s*", value)
    if not m or not 0 < float(m.group(1)) < float(m.group(2)):
        raise click.BadParameter(f"{value!r}: give LO-HI in Hz with 0 < LO < HI, e.g. 1-12.5")
    return float(m.group(1)), float(m.group(2))


def _timing(ctx, param, value):
    if value is None:
        return None
    mode, _, amount = value.partition("=")
    mode = mode.strip().lower()
    if mode not in ("none", "constant", "accel"):
        raise click.BadParameter(f"{value!r}: use constant, accel, none, optionally =AMOUNT (e.g. accel=1.5)")
    return mode, (_scale(amount, "--timing") if amount else None)


def _read_pose(spec: str, *, what: str, walk=None, body=None):
    """A one-frame pose from ``FILE.bvh:FRAME`` or ``FILE.bvh:mean`` and its scale (``=SCALE``).

    ``body`` (the walk's joint roles) is used for a mean key pose when the
    file has the walk's joints.
    """

    m = _POSE.fullmatch(spec)
    if not m:
        raise click.BadParameter(
            f"{spec!r}: use FILE.bvh:FRAME or FILE.bvh:mean, optionally =SCALE", param_hint=what
        )
    path = Path(m.group("path"))
    motion = read_bvh(path)
    frame = m.group("frame").lower()
    try:
        same = walk is not None and motion.skeleton.names == walk.skeleton.names
        if frame == "mean":
            pose = mean_key_pose(motion, body=body if same else None)
        else:
            pose = pose_at(motion, int(frame))
    except ValueError as err:
        if frame != "mean":
            raise click.BadParameter(f"{spec!r}: {err}", param_hint=what) from None
        raise InputUnreadable(path, f"cannot take a mean key pose: {err}") from None
    scale = _scale(m.group("scale"), what) if m.group("scale") else 1.0
    return pose, scale


def build_config(
    *,
    recipe,
    paths,
    bands,
    timing,
    postures,
    feet: bool,
    fade: bool,
    poses=(),
    neutral=None,
    skeleton=None,
    body=None,
):
    """The :class:`~videoloop.style.modify.ModifyConfig` of the command's options.

    ``poses`` are ``(pose, scale)`` pairs read from BVH frames; ``neutral`` the
    neutral pose they are measured from (default: the walk's mean key pose,
    made by the caller).
    """
    import dataclasses

    cfg = ModifyConfig()
    if recipe:
        try:
            cfg = _recipe(recipe)
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint="--recipe") from None
    pc = cfg.paths
    if paths is not None:
        pc = dataclasses.replace(pc, gain=paths)
    if bands is not None:
        pc = dataclasses.replace(pc, bands_hz=bands)
    tc = cfg.timing
    if timing is not None:
        mode, amount = timing
        try:
            tc = TimingConfig(mode=mode) if amount is None else TimingConfig(mode=mode, amount=amount)
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint="--timing") from None
    extra = []
    for spec in postures:
        name, _, s = spec.partition("=")
        name = name.strip().lower().replace("-", "_")
        if name not in POSTURE_PRESETS:
            raise click.BadParameter(
                f"{spec!r}: choose from {', '.join(POSTURE_PRESETS)}", param_hint="--posture"
            )
        extra.append((name, _scale(s, "--posture") if s else 1.0))
    for k, (pose, scale) in enumerate(poses):
        if skeleton is not None and pose.skeleton.names != skeleton.names:
            raise click.BadParameter(
                f"{pose.name}: the pose's skeleton has other joints than the walk's", param_hint="--pose"
            )
        extra.append((posture_difference(neutral, pose, name=pose.name or f"pose{k}", body=body), scale))
    return dataclasses.replace(
        cfg,
        paths=pc,
        timing=tc,
        postures=cfg.postures + tuple(extra),
        feet=feet,
        fade=cfg.fade if fade else None,
    )


@click.command(
    epilog="""\b
Examples:
  videoloop style modify walk.bvh --recipe sad -o sad_walk.bvh
  videoloop style modify walk.bvh --paths 1.5 --timing accel -o angry_walk.bvh
  videoloop style modify walk.bvh --paths 0.5 --bands 1-12.5 --no-feet -o sliding.bvh
  videoloop style modify walk.bvh --posture head_down=0.5 --posture hands_close -o shy.bvh
  videoloop style modify walk.bvh --pose poses.bvh:12 --neutral poses.bvh:0 -o posed.bvh
  videoloop style modify walk.bvh --recipe strong --posture elbows_out=1.5 -o stronger.bvh --force
  videoloop style modify robot.bvh --joint-map robot_joints.json --recipe tired -o tired_robot.bvh
"""
)
@click.argument("walk", type=click.Path(path_type=Path))
@click.option(
    "--paths",
    type=click.FloatRange(min=0),
    help="Gain of the middle frequency bands: < 1 shorter motion paths, > 1 longer (default 1, or the recipe's).",
)
@click.option("--bands", callback=_bands, help="Bands that get the gain, LO-HI in Hz (default 1-12.5).")
@click.option(
    "--timing", callback=_timing, help="constant[=AMOUNT 0..1] or accel[=AMOUNT] (default 1), or none."
)
@click.option(
    "--posture",
    "postures",
    multiple=True,
    help="Posture preset NAME[=SCALE] (see `videoloop style list`); repeat to combine; added last.",
)
@click.option(
    "--pose",
    "poses",
    multiple=True,
    help="Expressive pose FILE.bvh:FRAME (or FILE.bvh:mean, a walk's mean key pose), optionally =SCALE.",
)
@click.option(
    "--neutral",
    help="Neutral pose FILE.bvh:FRAME or FILE.bvh:mean that --pose and presets are measured from "
    "(default: the walk's own mean key pose).",
)
@click.option("--recipe", help="One of the paper's intended styles (see `videoloop style list`).")
@click.option(
    "--feet/--no-feet", default=True, show_default=True, help="Repair sliding feet after a path change."
)
@click.option(
    "--fade/--no-fade",
    default=True,
    show_default=True,
    help="Fade the posture change out where a limb is far from its neutral place.",
)
@click.option(
    "--joint-map",
    "joint_map",
    type=click.Path(path_type=Path),
    help="JSON file from role to joint name, for skeletons the joint finder does not know.",
)
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True, help="BVH file to write.")
@force_option
@json_option
@quiet_option
def modify(
    walk: Path,
    paths,
    bands,
    timing,
    postures,
    poses,
    neutral,
    recipe,
    feet: bool,
    fade: bool,
    joint_map: Path | None,
    output: Path,
    force: bool,
    as_json: bool,
    quiet: bool,
) -> None:
    """Change a WALK's posture, motion-path length and timing (Lehtonen & Takala), or apply a recipe."""

    check_writable_target(output, force=force)
    jm = None
    if joint_map is not None:
        jm = load_joint_map(joint_map)
    m = read_bvh(walk)
    try:
        body = find_body(m.skeleton, joint_map=jm)
    except ValueError as err:
        raise InputUnreadable(
            walk, f"not a biped skeleton the style tools know: {err} (a --joint-map can name the joints)"
        ) from None
    pose_list = [_read_pose(p, what="--pose", walk=m, body=body) for p in poses]
    if neutral is not None:
        neutral_pose, _ = _read_pose(neutral, what="--neutral", walk=m, body=body)
        if neutral_pose.skeleton.names != m.skeleton.names:
            raise click.BadParameter(
                "the neutral pose's skeleton has other joints than the walk's", param_hint="--neutral"
            )
    else:
        neutral_pose = mean_key_pose(m, body=body) if (poses or postures or recipe) else None
    cfg = build_config(
        recipe=recipe,
        paths=paths,
        bands=bands,
        timing=timing,
        postures=postures,
        feet=feet,
        fade=fade,
        poses=pose_list,
        neutral=neutral_pose,
        skeleton=m.skeleton,
        body=body,
    )
    if not quiet and not as_json:
        click.echo(f"modifying {m.n_frames} frames...", err=True)
    try:
        out = modify_walk(m, config=cfg, neutral=neutral_pose, body=body)
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    write_bvh(out, output, force=force)
    edges = band_edges(m.fps, min_hz=cfg.paths.min_hz)
    gains = band_gains(edges, cfg.paths.bands_hz, cfg.paths.gain)
    info = {
        "path": str(output),
        "source": str(walk),
        "frames": out.n_frames,
        "fps": m.fps,
        "recipe": recipe,
        "paths": {
            "gain": cfg.paths.gain,
            "bands_hz": [
                [round(float(edges[k + 1]), 4), round(float(edges[k]), 4)]
                for k in range(len(gains))
                if gains[k] != 1.0
            ],
        },
        "feet_repair": bool(cfg.feet),  # after a path change, and after a posture that moves the legs
        "timing": {
            "mode": cfg.timing.mode,
            "amount": cfg.timing.amount if cfg.timing.mode != "none" else 0.0,
        },
        "postures": [{"name": p if isinstance(p, str) else p.name, "scale": s} for p, s in cfg.postures],
        "fade": cfg.fade is not None,
    }
    if as_json:
        click.echo(json.dumps(info, indent=1))
    elif not quiet:
        what = []
        if cfg.paths.gain != 1.0:
            lo_hi = info["paths"]["bands_hz"]
            span = f"{lo_hi[-1][0]:g}-{lo_hi[0][1]:g} Hz" if lo_hi else "no band"
            what.append(f"paths x{cfg.paths.gain:g} ({span}{', feet repaired' if cfg.feet else ''})")
        if cfg.timing.mode != "none":
            what.append(f"timing {cfg.timing.mode}={cfg.timing.amount:g}")
        what += [f"{d['name']}={d['scale']:g}" for d in info["postures"]]
        label = f"{recipe}: " if recipe else ""
        click.echo(f"wrote {output}: {label}{', '.join(what) or 'unchanged'}; {out.n_frames} frames")


def procedural_lines() -> list[str]:
    """``style list``'s lines for the procedural recipes and posture presets."""

    lines = ["", "procedural recipes (Lehtonen & Takala; videoloop style modify WALK --recipe NAME):"]
    for name, r in RECIPES.items():
        lines.append(f"  {name:<18} {' '.join(r.letters):<6} {r.describe()}")
    letters = ", ".join(f"{k} {v[1].replace('_', ' ')}" for k, v in MODIFICATIONS.items())
    lines.append(f"  (modifications: {letters})")
    lines += ["", "posture presets (videoloop style modify WALK --posture NAME[=SCALE]):"]
    lines += [f"  {name:<18} {what}" for name, what in POSTURE_PRESETS.items()]
    return lines
