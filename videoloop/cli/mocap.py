"""``videoloop mocap``: look at, analyse and render BVH motion capture."""

from __future__ import annotations

import json
import re
from pathlib import Path

import click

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


def _size(ctx, param, value):
    if value is None:
        return None
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", value)
    if not m or int(m.group(1)) < 16 or int(m.group(2)) < 16:
        raise click.BadParameter(f"{value!r} is not WIDTHxHEIGHT with both >= 16 (e.g. 640x480)")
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
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@json_option
def info(bvh: Path, as_json: bool) -> None:
    """Skeleton, channels, timing and measurements of a BVH file."""
    from ..mocap import read_bvh
    from ..mocap.body import find_body, measure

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
    try:
        body = find_body(sk)
        meas = measure(m, body=body)
        out["measurements_units"] = {k: round(v, 3) for k, v in vars(meas).items()}
        out["hips"] = sk.names[body.hips]
    except ValueError as err:
        out["measurements_units"] = None
        out["note"] = f"not a humanoid skeleton: {err}"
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
        click.echo(
            f"hips {out['hips']}; leg {mm['leg_length']:.1f}, arm {mm['arm_length']:.1f}, "
            f"hip width {mm['hip_width']:.1f}, shoulder width {mm['shoulder_width']:.1f} (file units)"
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
@json_option
def gait(bvh: Path, cycle: bool, as_json: bool) -> None:
    """Foot contacts, steps and their key poses (contact, down, passing, up), and the cycle."""
    from ..errors import NoLoopFound
    from ..mocap import read_bvh
    from ..mocap.gait import analyse_gait, walk_cycle

    m = read_bvh(bvh)
    g = analyse_gait(m)
    out = {
        "path": str(bvh),
        "fps": m.fps,
        "frames": m.n_frames,
        "steps": _steps_json(g),
        "step_frames": None if g.step_frames != g.step_frames else g.step_frames,
        "stride_frames": None if g.stride_frames != g.stride_frames else g.stride_frames,
    }
    if cycle:
        try:
            sel = walk_cycle(m, gait=g)
            out["cycle"] = None if sel.best is None else {**sel.best.as_dict(m.fps), "good": bool(sel.good)}
        except NoLoopFound as err:
            out["cycle"] = {"error": str(err)}
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    click.echo(f"{bvh}: {len(g.steps)} steps, median {out['step_frames']} frames per step")
    click.echo("  foot   contact  down  passing   up   end")
    for s in g.steps:
        click.echo(f"  {s.foot:<6} {s.contact:7d} {s.down:5d} {s.passing:8d} {s.up:4d} {s.end:5d}")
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
@click.option("--size", callback=_size, default="640x480", show_default=True, help="Frame size WIDTHxHEIGHT.")
@force_option
@json_option
@quiet_option
def render(
    bvh: Path, output: Path, background: str, camera: str, size, force: bool, as_json: bool, quiet: bool
) -> None:
    """Draw a BVH walk as a shaded figure seen from the side."""
    from ..fsutil import check_writable_target
    from ..mocap import read_bvh
    from ..mocap.render import RenderConfig, write_render

    if background not in ("green", "transparent") and not re.fullmatch(
        r"#[0-9a-fA-F]{3}([0-9a-fA-F]{3})?", background
    ):
        raise click.BadParameter(
            f"{background!r}: use green, transparent or #RRGGBB", param_hint="--background"
        )
    if background == "transparent" and output.suffix.lower() == ".mp4":
        raise click.BadParameter(
            "an .mp4 cannot be transparent; use .webm, .mov or a folder of PNG frames",
            param_hint="--background",
        )
    check_writable_target(output, force=force)
    m = read_bvh(bvh)
    w, h = size
    if not quiet:
        click.echo(f"rendering {m.n_frames} frames at {w}x{h}...", err=True)
    result = write_render(
        m, output, config=RenderConfig(width=w, height=h, camera=camera), background=background, force=force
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
