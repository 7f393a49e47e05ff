"""Keeping the feet on the ground after an edit.

Edits that change leg rotations (a style, a retarget) move the feet: a
planted foot slides, or sinks through the floor. :func:`plant_feet` moves
the hips of the edited motion, frame by frame, so that

- its lowest foot point is as high above its resting height as the
  original's lowest foot point (no foot under the floor, no hovering), and
- wherever the original has a foot planted, the edited foot moves over the
  ground exactly as the original's did (no new skating).

It plays the part of the feet IK controllers the characteristic-mapping
paper had in Maya. Frames where nothing changed are left as they were.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .body import BodyMap, find_body
from .conventions import UP_AXIS
from .gait import FootContacts, foot_contacts
from .motion import Motion, forward_kinematics, shift_world

__all__ = ["plant_feet"]


def _points(body: BodyMap):
    out = {}
    for side, leg in (("left", body.left_leg), ("right", body.right_leg)):
        out[side] = [leg.foot] + ([leg.toe] if leg.toe is not None else [])
    return out


def plant_feet(
    edited: Motion,
    original: Motion,
    *,
    body: BodyMap | None = None,
    contacts: FootContacts | None = None,
    horizontal: bool = True,
) -> Motion:
    """Move the edited motion's hips so its feet touch and stay as the original's.

    Parameters
    ----------
    edited, original : Motion
        The same skeleton and number of frames (frame t of one is frame t of
        the other, before any retiming).
    body : BodyMap, optional
    contacts : FootContacts, optional
        The original's contacts (default: detected).
    horizontal : bool
        Also remove the sliding of planted feet (False: height only).

    Returns
    -------
    Motion
        ``edited`` with its travel channels changed.
    """
    if edited.n_frames != original.n_frames or edited.skeleton.names != original.skeleton.names:
        raise ValueError("edited and original must have the same joints and number of frames")
    body = body or find_body(original.skeleton)
    Po = forward_kinematics(original).positions
    Pe = forward_kinematics(edited).positions
    if len(Po) < 2:
        return edited
    contacts = contacts or foot_contacts(original, body=body, positions=Po)
    pts = _points(body)
    allp = pts["left"] + pts["right"]
    rest = np.percentile(Po[:, allp, UP_AXIS], 5, axis=0)
    low_o = (Po[:, allp, UP_AXIS] - rest).min(axis=1)
    low_e = (Pe[:, allp, UP_AXIS] - rest).min(axis=1)
    delta = np.zeros((len(Po), 3))
    delta[:, UP_AXIS] = low_o - low_e
    if horizontal:
        horiz = [a for a in range(3) if a != UP_AXIS]
        corr = np.zeros((len(Po) - 1, len(horiz)))
        weight = np.zeros(len(Po) - 1)
        for side, c in (("left", contacts.left), ("right", contacts.right)):
            w = gaussian_filter1d(c.astype(np.float64), sigma=1.0, mode="nearest")
            w = np.minimum(w[1:], w[:-1])
            fo = Po[:, pts[side]].mean(axis=1)[:, horiz]
            fe = Pe[:, pts[side]].mean(axis=1)[:, horiz]
            corr -= w[:, None] * (np.diff(fe, axis=0) - np.diff(fo, axis=0))
            weight += w
        corr /= np.maximum(weight, 1.0)[:, None]
        delta[1:, horiz] = np.cumsum(corr, axis=0)
    return shift_world(edited, delta)
