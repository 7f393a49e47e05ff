"""Drawing a mocap walk as a shaded figure seen from the side.

The camera looks across the walk (from the performer's right side when the
walk goes to the right of the screen): screen x is the walking direction,
screen y the up axis. Each bone is a capsule (outline, body, highlight),
drawn far to near; limbs on the camera's side are light, the far side's
dark, the torso and head between, so the legs read clearly as they cross.
Frames are straight-alpha RGBA on a transparent background; the export code
(:func:`videoloop.export.write_movie`, ``write_gif``, ``write_frames``,
``render_plate``) lays them on a green screen or keeps the alpha.

Camera ``'fixed'`` frames the whole walk, centred, so the figure crosses the
view (:func:`fixed_frame_size` gives the frame width at which the figure is
as tall as the frame allows);
``'follow'`` keeps the hips at the centre and turns each frame about the hips
so that the body's smoothed heading (:func:`~videoloop.mocap.pose.facing`)
stays the clip's mean heading: the figure walks in place and turns in place
(a walker on a curve is drawn like one on a line), so a cycle's first and
last frames meet on screen as they do in the heading-free pose features
that chose it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d

from ..export import compose_background, write_frames, write_gif, write_movie
from .body import BodyMap, find_body, measure
from .conventions import UP_AXIS
from .motion import Motion, forward_kinematics
from .pose import facing, travel_direction

__all__ = [
    "RenderConfig",
    "RenderLayout",
    "render_layout",
    "render_rgba",
    "write_render",
    "fixed_frame_size",
    "GREEN_SCREEN",
]

#: The chroma-key green the figure is laid on for ``background='green'``.
GREEN_SCREEN = "#00b140"

_NEAR = np.array([236, 226, 214], np.float64)
_MID = np.array([178, 170, 162], np.float64)
_FAR = np.array([104, 98, 94], np.float64)


@dataclass(frozen=True)
class RenderConfig:
    """How the figure is drawn.

    Parameters
    ----------
    width, height : int
        Frame size in pixels (each >= 16; even sizes suit yuv420p movies).
    camera : {'fixed', 'follow'}
    margin : float
        Empty border as a fraction of the frame height.
    thickness : float
        Limb thickness as a fraction of the leg length.
    supersample : int
        Draw at this many times the size and scale down (smoother edges).
    scale : float, optional
        Pixels per file unit; default: fit the figure (and, for a fixed
        camera, the whole walk) into the frame. Give one value to draw
        several walks at the same size.
    """

    #: Accepted frame width and height in pixels (both): 8192 is 8K; larger
    #: frames would need gigabytes per frame while drawing (supersampled).
    SIZE_RANGE = (16, 8192)
    #: What ``write_render`` writes, by suffix (no suffix: a folder of PNG frames).
    SUFFIXES = (".mp4", ".webm", ".mov", ".gif", "")

    width: int = 640
    height: int = 480
    camera: str = "fixed"
    margin: float = 0.08
    thickness: float = 0.085
    supersample: int = 2
    scale: float | None = None

    def __post_init__(self):
        if self.camera not in ("fixed", "follow"):
            raise ValueError(f"camera must be 'fixed' or 'follow', got {self.camera!r}")
        lo, hi = self.SIZE_RANGE
        if not (lo <= self.width <= hi and lo <= self.height <= hi):
            raise ValueError(f"width and height must be in {lo}..{hi}, got {self.width!r}x{self.height!r}")
        if not 0 <= self.margin < 0.4:
            raise ValueError(f"margin must be in [0, 0.4), got {self.margin!r}")
        if not 0 < self.thickness < 0.5:
            raise ValueError(f"thickness must be in (0, 0.5), got {self.thickness!r}")
        if self.supersample not in (1, 2, 3, 4):
            raise ValueError(f"supersample must be 1..4, got {self.supersample!r}")
        if self.scale is not None and not self.scale > 0:
            raise ValueError(f"scale must be positive, got {self.scale!r}")


@dataclass(frozen=True, eq=False)
class RenderLayout:
    """Where the figure lands in every frame.

    Parameters
    ----------
    screen : (T, J, 2) ndarray of float64
        Pixel (x, y) of every joint.
    depth : (T, J) ndarray of float64
        Distance from the camera plane (larger = farther).
    scale : float
        Pixels per file unit.
    ground_line : int
        Image row of the ground (the feet's lowest level).
    pivot_x : (T,) ndarray of float64
        Image column of the hips.
    forward : (3,) ndarray of float64
        The walking direction (screen +x).
    centre : (T,) ndarray of float64
        The walking-direction coordinate at the frame's centre column.
    ground : float
        The up coordinate of the ground line.
    width : int
    turn : (T, 3, 3) ndarray of float64 or None
        The follow camera's per-frame turn about the up axis through
        ``pivot`` (heading drift removed), applied before projecting.
    pivot : (T, 3) ndarray of float64 or None
        The hips, the turn's centre.
    """

    screen: np.ndarray
    depth: np.ndarray
    scale: float
    ground_line: int
    pivot_x: np.ndarray
    forward: np.ndarray
    centre: np.ndarray
    ground: float
    width: int
    turn: np.ndarray | None = None
    pivot: np.ndarray | None = None

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel (x, y) of world points ``(T, ..., 3)`` -> ``(T, ..., 2)``."""
        pts = _turned(np.asarray(points, dtype=np.float64), self.turn, self.pivot)
        c = self.centre.reshape((-1,) + (1,) * (pts.ndim - 2))
        out = np.empty(pts.shape[:-1] + (2,))
        out[..., 0] = self.width / 2 + (pts @ self.forward - c) * self.scale
        out[..., 1] = self.ground_line - (pts[..., UP_AXIS] - self.ground) * self.scale
        return out


def render_layout(
    motion: Motion,
    *,
    config: RenderConfig = RenderConfig(),
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
) -> RenderLayout:
    """Project the walk onto the screen (see the module docstring)."""
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    fwd = travel_direction(P, body)
    turn = pivot = None
    if config.camera == "follow":
        turn, pivot = _heading_turn(P, body, fps=motion.fps)
        P = _turned(P, turn, pivot)
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    left = np.cross(up, fwd)
    depth = P @ left  # the camera is on the performer's right: far = larger 'left'
    figure = P[:, motion.skeleton.descendants(body.hips)]  # not a dummy root left at the origin
    sx = figure @ fwd
    sy = figure[..., UP_AXIS]
    ground = float(np.percentile(sy.min(axis=1), 2))
    leg = measure(motion, body=body, positions=P).leg_length
    top = float(sy.max()) + 0.25 * leg  # room for the head disc
    pad = 0.6 * config.thickness * leg
    W, H = config.width, config.height
    m = config.margin * H
    hips_x = sx[:, 0]
    if config.camera == "fixed":
        x0, x1 = float(sx.min()) - pad, float(sx.max()) + pad
        scale = min((W - 2 * m) / max(x1 - x0, 1e-9), (H - 2 * m) / max(top - ground + pad, 1e-9))
        cx = np.full(len(P), 0.5 * (x0 + x1))
    else:
        span = float(np.max(np.abs(sx - hips_x[:, None]))) + pad
        scale = min((W - 2 * m) / max(2 * span, 1e-9), (H - 2 * m) / max(top - ground + pad, 1e-9))
        cx = gaussian_filter1d(hips_x, sigma=2.0, mode="nearest") if len(P) > 1 else hips_x
    if config.scale is not None:
        scale = config.scale
    ground_line = int(round(H - m))
    if config.camera == "fixed":
        # the walk's extent centred in the frame (a frame wider than the walk leaves room at the sides,
        # a narrower one above and below)
        ground_line = int(round(0.5 * (H + (top - ground) * scale)))
    layout = RenderLayout(
        screen=np.zeros(P.shape[:2] + (2,)),
        depth=depth,
        scale=float(scale),
        ground_line=ground_line,
        pivot_x=W / 2 + (hips_x - cx) * scale,
        forward=fwd,
        centre=cx,
        ground=ground,
        width=W,
    )
    object.__setattr__(layout, "screen", layout.project(P))  # P is turned already
    object.__setattr__(layout, "turn", turn)
    object.__setattr__(layout, "pivot", pivot)
    return layout


def _heading_turn(P: np.ndarray, body: BodyMap, *, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame turns about the up axis bringing the smoothed heading to the clip's mean heading."""
    f = facing(P, body, fps=fps)
    mean = f.mean(axis=0)
    if np.linalg.norm(mean) < 0.3:  # the walker turns all the way round: keep the first heading
        mean = f[0]
    mean = mean / np.linalg.norm(mean)
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    angle = np.arctan2(np.cross(f, mean) @ up, f @ mean)
    c, s = np.cos(angle), np.sin(angle)
    # Rodrigues' rotation about ``up`` (unit): R = I + s [u]x + (1 - c) [u]x^2
    K = np.array([[0, -up[2], up[1]], [up[2], 0, -up[0]], [-up[1], up[0], 0]])
    R = np.eye(3)[None] + s[:, None, None] * K[None] + (1 - c)[:, None, None] * (K @ K)[None]
    return R, P[:, body.hips].copy()


def _turned(pts: np.ndarray, turn: np.ndarray | None, pivot: np.ndarray | None) -> np.ndarray:
    """World points ``(T, ..., 3)`` turned per frame about ``pivot`` (unchanged when ``turn`` is None)."""
    if turn is None:
        return pts
    shape = (len(pts),) + (1,) * (pts.ndim - 2) + (3,)
    c = pivot.reshape(shape)
    rel = (pts - c).reshape(len(pts), -1, 3)
    return np.einsum("tab,tnb->tna", turn, rel).reshape(pts.shape) + c


def fixed_frame_size(
    motion: Motion,
    *,
    height: int = 480,
    max_width: int = 4096,
    config: RenderConfig | None = None,
    body: BodyMap | None = None,
) -> tuple[int, int]:
    """The frame size ``(width, height)`` that frames the whole walk for the fixed camera.

    The height is given; the width follows the walk's extent along its
    direction, so the figure is drawn as large as with the follow camera
    (its height fills the frame but for the margins). Even sizes, at least
    4:3 wide; a walk too long for ``max_width`` gets ``max_width`` (and a
    smaller figure).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> fixed_frame_size(synthetic_walk(n_strides=4).motion)
    (782, 480)
    """
    config = config or RenderConfig(height=height, camera="fixed")
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    fwd = travel_direction(P, body)
    figure = P[:, motion.skeleton.descendants(body.hips)]
    sx, sy = figure @ fwd, figure[..., UP_AXIS]
    leg = measure(motion, body=body, positions=P).leg_length
    ground = float(np.percentile(sy.min(axis=1), 2))
    pad = 0.6 * config.thickness * leg
    tall = float(sy.max()) + 0.25 * leg - ground + pad
    m = config.margin * height
    scale = (height - 2 * m) / max(tall, 1e-9)
    width = (float(sx.max() - sx.min()) + 2 * pad) * scale + 2 * m
    width = int(min(max_width, max(np.ceil(height * 4 / 3), np.ceil(width))))
    return width + (width % 2), height + (height % 2)


def _bones(motion: Motion, body: BodyMap):
    sk = motion.skeleton
    below = set(sk.descendants(body.hips))
    left = set(sk.descendants(body.left_leg.upper)) | set(
        sk.descendants(body.left_arm.clavicle if body.left_arm.clavicle is not None else body.left_arm.upper)
    )
    right = set(sk.descendants(body.right_leg.upper)) | set(
        sk.descendants(
            body.right_arm.clavicle if body.right_arm.clavicle is not None else body.right_arm.upper
        )
    )
    out = []
    for j in below:
        p = sk.parents[j]
        if j == body.hips or p < 0:
            continue
        side = "left" if j in left else "right" if j in right else "mid"
        if side != "mid" and p not in (left if side == "left" else right):
            # the bone from the pelvis / chest to a limb's first joint belongs to the trunk
            side = "mid"
        out.append((p, j, side))
    return out


def _shade(rgb: np.ndarray, f: float) -> tuple:
    return tuple(float(v) for v in np.clip(rgb * f, 0, 255))


def _draw_capsule(img, alpha, a, b, radius, colour, sub):
    a = tuple(int(round(v * sub)) for v in a)
    b = tuple(int(round(v * sub)) for v in b)
    r = max(1, int(round(radius * sub)))
    outline = _shade(colour, 0.55)
    for canvas, col in ((img, outline), (alpha, 255)):
        cv2.line(canvas, a, b, col, 2 * r + 2 * sub, cv2.LINE_AA)
    cv2.line(img, a, b, tuple(colour), 2 * r, cv2.LINE_AA)
    hr = max(1, r // 3)
    off = (int(round(-0.35 * r)), int(round(-0.35 * r)))
    cv2.line(
        img,
        (a[0] + off[0], a[1] + off[1]),
        (b[0] + off[0], b[1] + off[1]),
        _shade(colour, 1.12),
        2 * hr,
        cv2.LINE_AA,
    )


def render_rgba(
    motion: Motion,
    *,
    config: RenderConfig = RenderConfig(),
    layout: RenderLayout | None = None,
    body: BodyMap | None = None,
    frames=None,
) -> Iterator[np.ndarray]:
    """Draw each frame of the walk (or only ``frames``, a sequence of frame indices, in that order).

    Yields
    ------
    (H, W, 4) ndarray of uint8
        Straight-alpha RGBA, transparent around the figure.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> frames = list(render_rgba(synthetic_walk(n_strides=1).motion, config=RenderConfig(width=96, height=64)))
    >>> len(frames), frames[0].shape, frames[0].dtype, bool(frames[0][..., 3].max() == 255)
    (36, (64, 96, 4), dtype('uint8'), True)
    """
    body = body or find_body(motion.skeleton)
    fk = forward_kinematics(motion)
    layout = layout or render_layout(motion, config=config, body=body, positions=fk.positions)
    bones = _bones(motion, body)
    leg = measure(motion, body=body, positions=fk.positions).leg_length
    radius = 0.5 * config.thickness * leg * layout.scale
    sub = config.supersample
    W, H = config.width, config.height
    head = body.head
    sk = motion.skeleton
    head_parent = layout.screen[:, sk.parents[head]]
    trunk = {j: 2.2 for j in body.spine} | {j: 1.4 for j in body.neck} | {head: 1.4}
    if sk.end_sites[head] is not None and np.linalg.norm(sk.end_sites[head]) > 1e-6:
        tips = layout.project(fk.end_sites[:, head])
    else:
        kids = sk.children(head)
        tips = layout.screen[:, kids[0]] if kids else None
    for t in range(motion.n_frames) if frames is None else frames:
        img = np.zeros((H * sub, W * sub, 3), np.uint8)
        alpha = np.zeros((H * sub, W * sub), np.uint8)
        items = []
        for p, j, side in bones:
            d = 0.5 * (layout.depth[t, p] + layout.depth[t, j])
            base = {"left": _FAR, "right": _NEAR, "mid": _MID}[side]
            r = radius * (trunk.get(j, 1.3) if side == "mid" else 1.0)
            items.append((d, layout.screen[t, p], layout.screen[t, j], r, base))
        # the head: a disc over the head bone, or above the head joint when the bone has no length
        hp = layout.screen[t, head]
        tip = None if tips is None else tips[t]
        if tip is not None and np.linalg.norm(tip - hp) > 0.05 * leg * layout.scale:
            centre, hr = (
                0.5 * (hp + tip),
                max(0.5 * float(np.linalg.norm(tip - hp)), 0.09 * leg * layout.scale),
            )
        else:
            v = hp - head_parent[t]
            v = v / max(float(np.linalg.norm(v)), 1e-9)
            hr = 0.11 * leg * layout.scale
            centre = hp + v * hr
        items.append((float(layout.depth[t, head]), centre, centre, hr, _MID * 1.05))
        for _, a, b, r, colour in sorted(items, key=lambda it: -it[0]):
            _draw_capsule(img, alpha, a, b, r, colour, sub)
        if sub > 1:
            img = cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)
            alpha = cv2.resize(alpha, (W, H), interpolation=cv2.INTER_AREA)
        a = alpha.astype(np.float32) / 255.0
        rgb = np.where(a[..., None] > 0, img.astype(np.float32) / np.maximum(a[..., None], 1e-6), 0.0)
        yield np.dstack([np.clip(rgb + 0.5, 0, 255).astype(np.uint8), alpha])


def write_render(
    motion: Motion,
    dest,
    *,
    config: RenderConfig = RenderConfig(),
    background: str = "green",
    force: bool = False,
    crf: int | None = None,
    body: BodyMap | None = None,
):
    """Render a walk to a movie, a GIF or a folder of PNG frames.

    Parameters
    ----------
    motion : Motion
    body : BodyMap, optional
        The skeleton's roles (default: found).
    dest : str or Path
        ``.mp4`` (H.264, yuv420p; green only), ``.webm`` (VP9, with alpha when
        transparent), ``.mov`` (ProRes 4444), ``.gif``, or a folder (no
        suffix): PNG frames ``<name>.0001.png ...`` with a JSON sidecar.
    background : {'green', 'transparent'} or '#rrggbb'
    force : bool
        Replace an existing output.

    Returns
    -------
    MovieInfo or GifInfo or Path
        What the export writer returns.

    Raises
    ------
    ValueError
        A transparent background for ``.mp4``, or an unknown suffix.
    OutputRefused
    """

    dest = Path(dest)
    bg = GREEN_SCREEN if background == "green" else background
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    layout = render_layout(motion, config=config, body=body, positions=P)
    frames = render_rgba(motion, config=config, layout=layout, body=body)
    suffix = dest.suffix.lower()
    if suffix in (".mp4", ".webm", ".mov"):
        if bg == "transparent" and suffix == ".mp4":
            raise ValueError(
                "background: an .mp4 cannot keep transparency; write .webm (VP9 with alpha), "
                ".mov or a folder of PNG frames"
            )
        return write_movie(frames, dest, fps=motion.fps, background=bg, crf=crf, force=force)
    if suffix == ".gif":
        return write_gif(frames, dest, fps=motion.fps, background=bg, force=force)
    if suffix == "":
        if bg != "transparent":
            frames = (
                np.dstack([compose_background(f, bg), np.full(f.shape[:2], 255, np.uint8)]) for f in frames
            )
        return write_frames(
            frames,
            dest,
            name=motion.name or "mocap",
            fps=motion.fps,
            ground_line=layout.ground_line,
            pivot_x=int(round(float(np.median(layout.pivot_x)))),
            source_frames=list(range(motion.n_frames)),
            force=force,
            extra={"camera": config.camera, "source": motion.name},
        )
    raise ValueError(f"dest: suffix must be .mp4, .webm, .mov, .gif or none (a folder), got {dest.name!r}")
