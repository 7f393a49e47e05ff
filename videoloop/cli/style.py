"""``videoloop style``: learn a characteristic from mocap and embed it into a walk."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from ..errors import InputUnreadable
from ..fsutil import atomic_file, check_writable_target
from ..mocap import read_bvh, write_bvh
from ..mocap.body import BODY_PARTS, find_body
from ..mocap.skeletons import SkeletonUnrecognised, load_joint_map
from ..style import embed as embed_style
from ..style import learn as learn_style
from ..style import list_presets, mix_ratio, resolve_style, save_preset, styles_dir
from ..style.modify import MODIFICATIONS, POSTURE_PRESETS, RECIPES
from ..style.preset import parse_style_spec
from ..style.proportional import (
    EmbedConfig,
    blend_presets,
    embed_with_facts,
    learn_proportional,
    save_proportional,
)
from ..style.proportional import blender_addon as addon
from ..style.proportional.editor import EditorSession, serve_editor
from .options import force_option, json_option, quiet_option
from .style_modify import procedural_lines

__all__ = ["style"]


def _joint_map_option(f):
    return click.option(
        "--joint-map",
        "joint_map",
        type=click.Path(path_type=Path),
        default=None,
        help="JSON file from role to joint name, for skeletons the joint finder does not know.",
    )(f)


def _biped(motion, path: Path, jm) -> None:
    """A skeleton that is not a recognised biped is 'input unreadable' (exit 4), as in ``mocap``."""

    try:
        find_body(motion.skeleton, joint_map=jm)
    except SkeletonUnrecognised as err:
        raise InputUnreadable(path, str(err)) from err


def _joint_map(path: Path | None):
    if path is None:
        return None

    return load_joint_map(path)


_LIBRARY_HELP = "Library folder (presets live in <library>/styles/); default $VIDEOLOOP_LIBRARY or ./library."


@click.group(
    epilog="""\b
Examples:
  videoloop style learn normal.bvh old.bvh --name elderly
  videoloop style embed walk.bvh --style elderly --start 0 --end 44 -o old_walk.bvh
  videoloop style learn normal.bvh sad.bvh --name sad --method proportional
  videoloop style embed cmu_walk.bvh --style sad=0.3 -o a_little_sad.bvh
  videoloop style editor walk.bvh -o styled.bvh
  videoloop style list
"""
)
def style() -> None:
    """Characteristics (elderly, sad, ...) learned from mocap and embedded into walks."""


def _licence_beside(*paths: Path) -> str | None:
    for p in paths:
        for name in ("LICENSE", "LICENCE", "LICENSE.txt", "LICENSE.md", "COPYING"):
            f = p.resolve().parent / name
            if f.is_file():
                try:
                    first = next(
                        (ln.strip() for ln in f.read_text(errors="replace").splitlines() if ln.strip()), ""
                    )
                except OSError:
                    continue
                if first:
                    return f"{first[:120]} (from {f.name} beside {p.name})"
    return None


@style.command(
    epilog="""\b
Examples:
  videoloop style learn normal_001.bvh old_001.bvh --name elderly
  videoloop style learn normal.bvh sad.bvh --name sad --smoothing 0.3 -o sad.json
  videoloop style learn normal.bvh tired.bvh --name tired --library ~/mocap-library --force
  videoloop style learn normal.bvh sad.bvh --name sad-any --method proportional
"""
)
@click.argument("neutral", type=click.Path(path_type=Path))
@click.argument("styled", type=click.Path(path_type=Path))
@click.option("--name", required=True, help="Name of the characteristic (the preset's name).")
@click.option(
    "--method",
    type=click.Choice(["keyframe", "proportional"]),
    default="keyframe",
    show_default=True,
    help="keyframe (the default): characteristic mapping of key-pose channels (Angare & De Martino), for "
    "the skeleton it was learned on; proportional: the proportional walk model (Romeo et al.), any biped.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    help="Preset file to write (default <library>/styles/NAME.json).",
)
@click.option("--library", type=click.Path(path_type=Path), help=_LIBRARY_HELP)
@click.option(
    "--smoothing",
    type=click.FloatRange(0, 1),
    default=0.5,
    show_default=True,
    help="Mean filter over each map: 0 none .. 1 complete average (a constant shift); keyframe only. "
    "(Was --strength, which now means only the blend factor of `style embed`.)",
)
@click.option(
    "--licence",
    help="Licence of the source motions, kept in the preset (default: a LICENSE file beside them).",
)
@_joint_map_option
@force_option
@json_option
@quiet_option
def learn(
    neutral: Path,
    styled: Path,
    name: str,
    method: str,
    output: Path | None,
    library: Path | None,
    smoothing: float,
    licence: str | None,
    joint_map: Path | None,
    force: bool,
    as_json: bool,
    quiet: bool,
) -> None:
    """Learn a characteristic from a NEUTRAL walk and the same walk performed STYLED.

    The default method is keyframe; --method proportional learns the
    proportional walk model instead (presets of both kinds live side by side).
    """
    import re

    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise click.BadParameter(f"{name!r}: use letters, digits, '-', '_' or '.'", param_hint="--name")
    dest = output if output is not None else styles_dir(library) / f"{name}.json"
    check_writable_target(dest, force=force)
    n, s = read_bvh(neutral), read_bvh(styled)
    jm = _joint_map(joint_map)
    _biped(n, neutral, jm)
    _biped(s, styled, jm)
    if method == "proportional":
        _learn_proportional(n, s, name, neutral, styled, dest, licence, jm, force, as_json, quiet)
        return
    try:
        preset = learn_style(
            n,
            s,
            name=name,
            smoothing=smoothing,
            neutral_path=neutral,
            styled_path=styled,
            licence=licence or _licence_beside(neutral, styled),
            joint_map=jm,
        )
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    save_preset(preset, dest, force=force)
    out = {
        "path": str(dest),
        "name": name,
        "timing_ratio": round(preset.timing_ratio, 4),
        "pairs": preset.source["pairs"],
        "channels": len(preset.channels),
        "licence": preset.source.get("licence"),
    }
    if as_json:
        click.echo(json.dumps(out, indent=1))
    elif not quiet:
        click.echo(
            f"wrote {dest}: {name}, {out['pairs']} step pairs, {out['channels']} channel maps, "
            f"timing ratio {out['timing_ratio']:.3f}"
        )


def _learn_proportional(n, s, name, neutral, styled, dest, licence, jm, force, as_json, quiet) -> None:

    try:
        preset = learn_proportional(
            n,
            s,
            name=name,
            neutral_path=neutral,
            styled_path=styled,
            licence=licence or _licence_beside(neutral, styled),
            joint_map=jm,
        )
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    save_proportional(preset, dest, force=force)
    src = preset.source
    out = {
        "path": str(dest),
        "name": name,
        "method": "proportional",
        "timing_ratio": round(preset.timing.ratio, 4),
        "stride_scale": round(preset.timing.stride_scale, 4),
        "steps": {"neutral": src["neutral"]["steps"], "styled": src["styled"]["steps"]},
        "conceptual": {k: v.get("pose") for k, v in preset.conceptual.items()},
        "licence": src.get("licence"),
    }
    if as_json:
        click.echo(json.dumps(out, indent=1))
    elif not quiet:
        c = out["conceptual"]
        click.echo(
            f"wrote {dest}: {name} (proportional), key poses of {sum(out['steps']['neutral'].values())} + "
            f"{sum(out['steps']['styled'].values())} steps, timing ratio {out['timing_ratio']:.3f}, "
            f"step length x{out['stride_scale']:.3f}, pose {c.get('neutral')} -> {c.get('styled')}"
        )


@style.command(
    epilog="""\b
Examples:
  videoloop style embed walk.bvh --style elderly --start 0 --end 44 -o old_walk.bvh
  videoloop style embed walk.bvh --style elderly=0.6 --style sad=0.4 -o mix.bvh
  videoloop style embed walk.bvh --style presets/tired.json --strength 0.5 --parts arms,torso -o out.bvh
  videoloop style embed cmu_walk.bvh --style sad=0.3 --style proud=0.5 -o mixed.bvh   (proportional presets)
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@click.option(
    "--style",
    "styles",
    multiple=True,
    required=True,
    help="Preset name in the library or path to a .json preset (either method), optionally =WEIGHT; "
    "repeat to mix (presets of one method).",
)
@click.option(
    "--start",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="First frame of the range (0-based).",
)
@click.option(
    "--end",
    type=click.IntRange(min=0),
    help="Last frame of the range (0-based, inclusive, as in `videoloop find`; default: the last frame).",
)
@click.option(
    "--strength",
    type=click.FloatRange(min=0),
    default=1.0,
    show_default=True,
    help="How much of the characteristic: 0 none, 1 as learned.",
)
@click.option(
    "--parts",
    help="Limit to body parts: comma-separated torso, head_neck, arms, legs (default all; keyframe only).",
)
@click.option(
    "--retime/--no-retime",
    default=True,
    show_default=True,
    help="Stretch the range by the timing ratio (proportional: also the step length, to the emotion's speed).",
)
@click.option(
    "--feet/--no-feet",
    default=True,
    show_default=True,
    help="Keep the feet on the ground and unslipping (proportional presets always do, by IK).",
)
@click.option(
    "--values",
    type=click.Choice(["offset", "emotion"]),
    default="offset",
    show_default=True,
    help="Proportional presets: add the emotion's change from its own neutral walk (offset), or move "
    "the walk's key-pose positions to the emotion's own proportional values (emotion).",
)
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True, help="BVH file to write.")
@click.option("--library", type=click.Path(path_type=Path), help=_LIBRARY_HELP)
@_joint_map_option
@force_option
@json_option
@quiet_option
def embed(
    bvh: Path,
    styles,
    start: int,
    end: int | None,
    strength: float,
    parts: str | None,
    retime: bool,
    feet: bool,
    values: str,
    output: Path,
    library: Path | None,
    joint_map: Path | None,
    force: bool,
    as_json: bool,
    quiet: bool,
) -> None:
    """Embed one or more characteristics into frames START..END-1 of a BVH walk.

    Keyframe presets need the skeleton they were learned on; proportional
    presets apply to any biped (Bandai, CMU, Mixamo, ... in any unit).
    """

    part_list = None
    if parts:
        part_list = tuple(p.strip() for p in parts.split(",") if p.strip())
        bad = [p for p in part_list if p not in BODY_PARTS]
        if bad or not part_list:
            raise click.BadParameter(f"{parts!r}: choose from {', '.join(BODY_PARTS)}", param_hint="--parts")
    weighted = []
    for spec in styles:
        try:
            name, w = parse_style_spec(spec)
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint="--style") from None
        weighted.append((resolve_style(name, library), w))
    check_writable_target(output, force=force)
    m = read_bvh(bvh)
    jm = _joint_map(joint_map)
    _biped(m, bvh, jm)
    # --end is inclusive on the command line, as everywhere; the library takes start .. stop - 1
    stop = m.n_frames if end is None else end + 1
    if not start < stop <= m.n_frames:
        raise click.BadParameter(
            f"the range {start}..{stop - 1} must lie in 0..{m.n_frames - 1} with start < end",
            param_hint="--start/--end",
        )
    methods = {getattr(p, "method", "keyframe") for p, _ in weighted}
    if len(methods) > 1:
        raise click.BadParameter(
            "mix presets of one method at a time (keyframe and proportional given); embed twice instead",
            param_hint="--style",
        )
    proportional = methods == {"proportional"}
    if proportional and part_list:
        raise click.BadParameter("--parts applies to keyframe presets only", param_hint="--parts")
    facts = None
    try:
        if proportional:
            cfg = EmbedConfig(strength=strength, retime=retime, start=start, end=stop, values=values)

            facts = embed_with_facts(m, weighted, config=cfg, body=find_body(m.skeleton, joint_map=jm))
            out = facts.motion
        else:
            out = embed_style(
                m,
                weighted,
                start,
                stop,
                strength=strength,
                parts=part_list,
                retime=retime,
                feet=feet,
                joint_map=jm,
            )
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    write_bvh(out, output, force=force)
    info = {
        "path": str(output),
        "styles": [{"name": p.name, "weight": w} for p, w in weighted],
        "start": start,
        "end": stop,
        "frames_in": m.n_frames,
        "frames_out": out.n_frames,
        "method": "proportional" if proportional else "keyframe",
        "timing_ratio": round(_mix_ratio(weighted, strength, proportional), 4) if retime else 1.0,
        "parts": list(part_list or BODY_PARTS),
        "strength": strength,
    }
    if facts is not None:
        info["unreached"] = _unreached(facts)
    if as_json:
        click.echo(json.dumps(info, indent=1))
    elif not quiet:
        names = ", ".join(f"{p.name}={w:g}" for p, w in weighted)
        click.echo(
            f"wrote {output}: {names} over frames {start}..{stop - 1}; {m.n_frames} -> {out.n_frames} frames"
        )
        u = info.get("unreached")
        if u and u["hands_frames"]:
            click.echo(
                f"note: a hand could not reach its proportional place in {u['hands_frames']} frames "
                f"(short by up to {100 * u['hands_max_arm']:.1f} % of the arm: the paper scales wrist.z by the "
                "leg length, and this body's arms are short for its legs)"
            )
        if u and u["hips_drop_max_leg"] > 0:
            click.echo(
                f"note: the hips came down by up to {100 * u['hips_drop_max_leg']:.1f} % of a leg so that the "
                "legs reach the feet's places (ankle.x is scaled by the hip width)"
            )


#: A hand or foot this close to its target (limb lengths) reached it.
_REACHED = 1e-3


def _unreached(facts) -> dict:
    """How often and how far the hands and feet fell short, and the hips came down (JSON-ready)."""
    hands = np.maximum(*facts.wrist_short.values())  # per frame, the shorter-falling hand
    feet = np.maximum(*facts.ankle_short.values())
    return {
        "hands_frames": int((hands > _REACHED).sum()),
        "hands_max_arm": round(float(hands.max()), 4),
        "feet_frames": int((feet > _REACHED).sum()),
        "feet_max_leg": round(float(feet.max()), 4),
        "hips_drop_max_leg": round(float(facts.hips_drop.max()), 4),
    }


def _mix_ratio(weighted, strength: float, proportional: bool) -> float:
    if proportional:
        return blend_presets(weighted, strength=strength).ratio

    return mix_ratio(weighted, strength=strength)


@style.command(
    epilog="""\b
Examples:
  videoloop style editor walk.bvh -o styled.bvh
  videoloop style editor walk.bvh -o styled.bvh --library ~/mocap-library --port 8765 --no-open
"""
)
@click.argument("bvh", type=click.Path(path_type=Path))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path), required=True, help="BVH file the page writes."
)
@click.option("--library", type=click.Path(path_type=Path), help=_LIBRARY_HELP)
@click.option(
    "--port", type=click.IntRange(0, 65535), default=0, show_default=True, help="Port (0: any free one)."
)
@click.option(
    "--open/--no-open", "open_browser", default=True, show_default=True, help="Open the page in a browser."
)
@force_option
def editor(bvh: Path, output: Path, library: Path | None, port: int, open_browser: bool, force: bool) -> None:
    """Edit a walk's style in the browser: one slider per preset, a live side view, a Write BVH button.

    The page also has the procedural modifications of `style modify`: a
    recipe chooser, motion-path gain, timing and posture-preset scales.

    Serves a page on 127.0.0.1 only (the printed address carries a token the
    page needs); stop with Ctrl-C. The page writes OUTPUT atomically; an
    existing file is replaced only with --force or once this session wrote it.
    """

    check_writable_target(output, force=True)  # the folder must be writable; existence is checked per write
    m = read_bvh(bvh)
    _biped(m, bvh, None)
    try:
        session = EditorSession(m, library, output, force=force)
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    try:
        server = serve_editor(session, port=port)
    except OSError as err:
        raise click.UsageError(f"cannot listen on 127.0.0.1:{port} ({err.strerror or err})") from None
    usable = sum(1 for e in session.entries if e["enabled"])
    click.echo(f"style editor for {bvh} ({usable} of {len(session.entries)} presets usable): {server.url}")
    click.echo("Ctrl-C to stop", err=True)
    if open_browser:
        import webbrowser

        webbrowser.open(server.url)
    try:
        threading_event = __import__("threading").Event()
        threading_event.wait()
    finally:
        server.shutdown()
        server.server_close()


@style.command(
    name="blender-addon",
    epilog="""\b
Examples:
  videoloop style blender-addon -o videoloop_styles.py
  (then in Blender: Edit > Preferences > Add-ons > Install..., the file; 3D view side bar, tab videoloop)
""",
)
@click.option(
    "-o", "--output", type=click.Path(path_type=Path), required=True, help="Add-on file to write (.py)."
)
@force_option
def blender_addon(output: Path, force: bool) -> None:
    """Write the Blender add-on: the library's presets as sliders on the active armature."""

    with atomic_file(output, force=force) as tmp:
        Path(tmp).write_text(Path(addon.__file__).read_text(encoding="utf-8"), encoding="utf-8")
    click.echo(f"wrote {output}")


def _procedural_json() -> dict:
    """``style list --json``'s recipes and posture presets (built into the library)."""

    recipes = [
        {
            "name": name,
            "letters": r.letters,
            "modifications": [
                {"letter": c, "kind": MODIFICATIONS[c][0], "what": MODIFICATIONS[c][1]} for c in r.letters
            ],
            "describe": r.describe(),
            "paths_gain": r.paths_gain,
            "timing": {"mode": r.timing.mode, "amount": r.timing.amount},
            "postures": [{"name": n, "scale": s} for n, s in r.postures],
        }
        for name, r in RECIPES.items()
    ]
    return {"recipes": recipes, "postures": [{"name": n, "what": w} for n, w in POSTURE_PRESETS.items()]}


@style.command(
    name="list",
    epilog="""\b
Examples:
  videoloop style list
  videoloop style list --library ~/mocap-library --json
""",
)
@click.option("--library", type=click.Path(path_type=Path), help=_LIBRARY_HELP)
@json_option
def list_(library: Path | None, as_json: bool) -> None:
    """The style presets in the library."""

    items = list_presets(library)
    if as_json:
        presets = [
            {
                "name": i.name,
                "path": str(i.path),
                "timing_ratio": i.timing_ratio,
                "channels": i.channels,
                "learned_from": i.learned_from,
                "licence": i.licence,
                "error": i.error,
                "method": i.method,
                "holds": i.holds,
            }
            for i in items
        ]
        click.echo(json.dumps({"presets": presets, **_procedural_json()}, indent=1))
        return
    if not items:
        click.echo(f"no style presets in {styles_dir(library)}")
    for i in items:
        if i.error:
            click.echo(f"{i.name:<16} DAMAGED: {i.error}")
        else:
            click.echo(f"{i.name:<16} timing x{i.timing_ratio:.3f}  {i.describe()}  from {i.learned_from}")

    for line in procedural_lines():
        click.echo(line)


from .style_modify import modify as _modify  # noqa: E402

style.add_command(_modify)
