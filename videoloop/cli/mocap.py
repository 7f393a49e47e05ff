"""``videoloop mocap``: look at, analyse and render BVH motion capture."""

from __future__ import annotations

import json
import re
from pathlib import Path

import click

from ..errors import InputUnreadable, NoLoopFound
from ..fsutil import check_writable_target
from ..mocap import read_bvh
from ..mocap.body import body_roles, find_body, measure
from ..mocap.gait import analyse_gait, walk_cycle
from ..mocap.render import RenderConfig, fixed_frame_size, write_render
from ..mocap.skeletons import SkeletonUnrecognised, load_joint_map
from ..mocap.walking import steady_walk
from ..style.proportional.conceptual import classify_walk  # the four-pose model (issue 16)
from .options import force_option, json_option, quiet_option

__all__ = ["mocap"]


@click.group(
    epilog="""\b
Examples:
  videoloop mocap info walk.bvh
  videoloop mocap gait walk.bvh --json
  videoloop mocap render walk.bvh -o walk.mp4 --camera follow
"""
)
def mocap() -> None:
    """Motion capture (BVH): information, gait analysis, rendering."""


def _joint_map_option(f):
    return click.option(
        "--joint-map",
        "joint_map",
        type=click.Path(path_type=Path),
        default=None,
        help="JSON file from role to joint name (hips, head, left_foot, left_upper_arm, spine: [...], ...) "
        "for skeletons named some other way; roles it leaves out are found as usual.",
    )(f)


def _load(bvh: Path, joint_map: Path | None):
    """The motion and its body map; a skeleton that is not a recognised biped is 'input unreadable'."""

    jm = None if joint_map is None else load_joint_map(joint_map)
    m = read_bvh(bvh)
    try:
        return m, find_body(m.skeleton, joint_map=jm)
    except SkeletonUnrecognised as err:
        raise InputUnreadable(bvh, str(err)) from err


def _size(ctx, param, value):

    if value is None:
        return None
    lo, hi = RenderConfig.SIZE_RANGE
    m = re.fullmatch(r"\s*(\d{1,9})\s*[xX]\s*(\d{1,9})\s*", value)
    if not m or not all(lo <= int(v) <= hi for v in m.groups()):
        raise click.BadParameter(f"{value[:40]!r} is not WIDTHxHEIGHT with both in {lo}..{hi} (e.g. 640x480)")
    return int(m.group(1)), int(m.group(2))


def _steps_json(gait) -> list[dict]:
    return [
        {
            "foot": s.foot,
            "contact": s.contact,
            "down": s.down,
            "passing": s.passing,
            "up": s.up,
            "end": s.end,
            "frames": s.frames,
        }
        for s in gait.steps
    ]


@mocap.command(
    epilog="""\b
Examples:
  videoloop mocap info walk.bvh
  videoloop mocap info walk.bvh --json
  videoloop mocap info odd_names.bvh --joint-map joints.json
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@_joint_map_option
@json_option
def info(bvh: Path, joint_map: Path | None, as_json: bool) -> None:
    """Skeleton, channels, timing, measurements, units and joint roles of a BVH file."""

    try:
        m, body = _load(bvh, joint_map)
    except InputUnreadable as err:
        if "not a biped skeleton" not in str(err):
            raise
        m, body, note = None, None, str(err).removeprefix(f"{bvh}: ")
    if m is None:
        m = read_bvh(bvh)
    sk = m.skeleton
    out = {
        "path": str(bvh),
        "joints": sk.n_joints,
        "channels": sk.n_channels,
        "frames": m.n_frames,
        "frame_time_s": m.frame_time_s,
        "fps": m.fps,
        "duration_s": round(m.duration_s, 4),
        "joint_names": list(sk.names),
        "rotation_orders": sorted({o for o in (sk.rotation_order(j) for j in range(sk.n_joints)) if o}),
    }
    if body is not None:
        meas = measure(m, body=body)
        out["measurements_units"] = {
            k: round(v, 3) for k, v in vars(meas).items() if k not in ("units", "metres_per_unit")
        }
        out["units"] = meas.units
        out["metres_per_unit"] = round(meas.metres_per_unit, 5)
        out["hips"] = sk.names[body.hips]
        out["roles"] = {role: sk.names[j] for j, role in sorted(body_roles(body).items())}

        out["conceptual"] = classify_walk(m, body=body).to_dict()
    else:
        out["measurements_units"] = None
        out["note"] = note
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    click.echo(
        f"{bvh}: {out['joints']} joints, {out['channels']} channels, {out['frames']} frames at "
        f"{out['fps']:g} fps (frame time {m.frame_time_s!r} s), {out['duration_s']:.2f} s"
    )
    click.echo(f"rotation orders: {', '.join(out['rotation_orders']) or 'none'}")
    if out["measurements_units"]:
        mm = out["measurements_units"]
        unit = {"cmu": "CMU units of 1/0.45 in", "unknown": "file units, unit unknown"}.get(
            out["units"], out["units"]
        )
        click.echo(
            f"hips {out['hips']}; leg {mm['leg_length']:.1f}, arm {mm['arm_length']:.1f}, "
            f"hip width {mm['hip_width']:.1f}, shoulder width {mm['shoulder_width']:.1f}, "
            f"height {mm['height']:.1f} ({unit}; about {out['metres_per_unit']:.4g} m each)"
        )
        r = out["roles"]
        click.echo(
            "legs "
            + ", ".join(r.get(f"left_{k}", "-") for k in ("upper_leg", "lower_leg", "foot", "toe"))
            + "; arms "
            + ", ".join(r.get(f"left_{k}", "-") for k in ("clavicle", "upper_arm", "lower_arm", "hand"))
            + f"; head {r['head']} (left side shown)"
        )
        c = out["conceptual"]
        click.echo(
            f"conceptual pose {c['pose']}: leads with the {c['centre_of_gravity']}; spine {c['spine']}"
        )
    else:
        click.echo(out["note"])


@mocap.command(
    epilog="""\b
Examples:
  videoloop mocap gait walk.bvh
  videoloop mocap gait walk.bvh --no-cycle --json
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@click.option(
    "--cycle/--no-cycle",
    default=True,
    show_default=True,
    help="Also find the seamless cycle with the video-looping selection.",
)
@_joint_map_option
@json_option
def gait(bvh: Path, cycle: bool, joint_map: Path | None, as_json: bool) -> None:
    """Foot contacts, steps and their key poses (contact, down, passing, up), and the cycle.

    The cycle is sought in the steady walking part (no start, stop or poses)
    at about 30 fps; the table marks the steady steps with '*'.
    """

    m, body = _load(bvh, joint_map)
    g = analyse_gait(m, body=body)
    steady = steady_walk(m, g, body=body)
    out = {
        "path": str(bvh),
        "fps": m.fps,
        "frames": m.n_frames,
        "steps": _steps_json(g),
        "step_frames": None if g.step_frames != g.step_frames else g.step_frames,
        "stride_frames": None if g.stride_frames != g.stride_frames else g.stride_frames,
        "steady": None
        if steady is None
        else {
            "start": steady.start,
            "stop": steady.stop,
            "steps": len(steady.steps),
            "step_frames": steady.step_frames,
            "stride_frames": steady.stride_frames,
        },
    }
    if cycle:
        try:
            sel = walk_cycle(m, gait=g, body=body, steady=steady)
            out["cycle"] = None if sel.best is None else {**sel.best.as_dict(m.fps), "good": bool(sel.good)}
        except NoLoopFound as err:
            out["cycle"] = {"error": str(err)}
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    click.echo(f"{bvh}: {len(g.steps)} steps, median {out['step_frames']} frames per step")
    click.echo("  foot   contact  down  passing   up   end")
    steady_steps = set() if steady is None else {(s.contact, s.end) for s in steady.steps}
    for s in g.steps:
        mark = "*" if (s.contact, s.end) in steady_steps else " "
        click.echo(f"{mark} {s.foot:<6} {s.contact:7d} {s.down:5d} {s.passing:8d} {s.up:4d} {s.end:5d}")
    if steady is not None:
        click.echo(
            f"steady walking: frames {steady.start}..{steady.stop} ({len(steady.steps)} steps, "
            f"stride {steady.stride_frames:g} frames)"
        )
    else:
        click.echo("steady walking: none found (fewer than 3 regular steps in a row)")
    c = out.get("cycle")
    if c and "error" not in c:
        click.echo(
            f"cycle: frames {c['start']}..{c['stop']} ({c['length']} frames, seam ratio "
            f"{c['seam_ratio']:.2f}, {'good' if c['good'] else 'not good'})"
        )
    elif c:
        click.echo(f"cycle: {c['error']}")


@mocap.command(
    epilog="""\b
Examples:
  videoloop mocap render walk.bvh -o walk.mp4
  videoloop mocap render walk.bvh -o walk.webm --background transparent --camera follow
  videoloop mocap render walk.bvh -o frames --background transparent --size 512x512
  videoloop mocap render walk.bvh -o walk.gif --camera follow --size 320x320
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    required=True,
    help=".mp4 (green screen), .webm (VP9, alpha when transparent), .mov, .gif, or a folder for PNG frames.",
)
@click.option("--background", default="green", show_default=True, help="green, transparent or #RRGGBB.")
@click.option(
    "--camera",
    type=click.Choice(["fixed", "follow"]),
    default="fixed",
    show_default=True,
    help="fixed: the figure crosses the view; follow: the camera follows the hips (walk in place).",
)
@click.option(
    "--size",
    callback=_size,
    default=None,
    help="Frame size WIDTHxHEIGHT. Default: 640x480 for --camera follow; for fixed, 480 high and as "
    "wide as the walk's extent needs for the figure to fill the height.",
)
@_joint_map_option
@force_option
@json_option
@quiet_option
def render(
    bvh: Path,
    output: Path,
    background: str,
    camera: str,
    size,
    joint_map: Path | None,
    force: bool,
    as_json: bool,
    quiet: bool,
) -> None:
    """Draw a BVH walk as a shaded figure seen from the side."""

    if background not in ("green", "transparent") and not re.fullmatch(
        r"#[0-9a-fA-F]{3}([0-9a-fA-F]{3})?", background
    ):
        raise click.BadParameter(
            f"{background!r}: use green, transparent or #RRGGBB", param_hint="--background"
        )
    if output.suffix.lower() not in RenderConfig.SUFFIXES:
        raise click.BadParameter(
            f"{output.suffix!r}: write .mp4, .webm, .mov, .gif or a folder (no suffix) of PNG frames",
            param_hint="-o",
        )
    if background == "transparent" and output.suffix.lower() == ".mp4":
        raise click.BadParameter(
            "an .mp4 cannot be transparent; use .webm, .mov or a folder of PNG frames",
            param_hint="--background",
        )
    check_writable_target(output, force=force)
    m, body = _load(bvh, joint_map)
    if size is None:
        size = fixed_frame_size(m, body=body) if camera == "fixed" else (640, 480)
    w, h = size
    if not quiet:
        click.echo(f"rendering {m.n_frames} frames at {w}x{h}...", err=True)
    result = write_render(
        m,
        output,
        config=RenderConfig(width=w, height=h, camera=camera),
        background=background,
        force=force,
        body=body,
    )
    out = {
        "path": str(output),
        "frames": m.n_frames,
        "fps": m.fps,
        "width": w,
        "height": h,
        "background": background,
        "camera": camera,
    }
    if as_json:
        click.echo(json.dumps(out, indent=1))
    elif not quiet:
        click.echo(f"wrote {output} ({m.n_frames} frames, {w}x{h}, {m.fps:g} fps)")
    del result
