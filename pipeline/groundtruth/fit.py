"""From part tracks to the ground-truth OKSM: joint fits relative to the base, and the order.

Each part's poses relative to the base go to the foundation's model selection
(``fit_pose_track``); a part that stays rigid is no joint. The manipulation order is the
order in which the joints start to move: the first frame whose state passes
``onset_share`` of the joint's range (and at least 2 degrees or 1 cm). A part whose fitted
states span less than 4 degrees or 2 cm while it is seen is no joint either ("still"): a
part seen only while closed gives a near-static track, on which model selection may pick a
hinge by a hair. A joint whose evidence is too weak (``JointEvidence``) is reported as
uncertain and left out of the OKSM rather than guessed. A joint that stands has its axis
refined on the part's marker corners (``corner_fit``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.fitting import FitConfig, JointFit, fit_pose_track
from pipeline.fitting.result import ModelName
from pipeline.geometry import invert, make_transform, nearest_point_on_line, transform_points
from pipeline.groundtruth.corner_fit import observations, refine_axis
from pipeline.groundtruth.links import PartTrack
from pipeline.oksm import OKSM, Joint

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PartFit:
    """What the fit made of one part."""

    part: str
    model: str
    onset: int | None
    observed: int
    scores: dict[str, float]
    uncertain: str = ""
    """Why the joint is too weakly evidenced to stand ("" when it stands)."""


@dataclass(frozen=True)
class JointEvidence:
    """What a fitted joint must show to enter the ground truth."""

    min_type_margin: float = 10.0
    """BIC lead over the other joint type (Kass and Raftery's "very strong" is 10)."""
    min_inlier_share: float = 0.6
    """Share of the part's observed frames the selected model explains."""
    max_travel_m: float = 1.0
    """Longest slider travel a piece of furniture has; past it a "slider" is a pose error."""

    def doubt(self, fit: JointFit, span: float) -> str:
        """Why ``fit`` (its states spanning ``span``) is too weak to stand, or ""."""
        best = fit.best
        other: ModelName = "prismatic" if best.model == "revolute" else "revolute"
        rival = fit.fits.get(other)
        lead = math.inf if rival is None or not rival.admissible else rival.bic - best.bic
        if lead < self.min_type_margin:
            return f"{best.model} leads {other} by {lead:.1f} BIC (< {self.min_type_margin:g})"
        share = float(best.inliers.mean())
        if share < self.min_inlier_share:
            return f"the {best.model} fit explains {share:.0%} of the frames (< {self.min_inlier_share:.0%})"
        if best.model == "prismatic" and span > self.max_travel_m:
            return f"a slider travelling {span:.2f} m (> {self.max_travel_m:g} m)"
        return ""


def _known(pose: Array | None) -> Array:
    assert pose is not None
    return pose


def _fill(states: Array, valid: NDArray[np.bool_]) -> Array:
    frames = np.arange(len(valid))
    return np.interp(frames, frames[valid], states[valid])


#: How far (m) the base's marker corners may stray from where the mean pose puts them, in 90 %
#: of the frames, for the cameras to count as static. In metres at the markers, not degrees: one
#: small marker's pose turns by degrees from frame to frame while its corners move by millimetres.
STATIC_SPREAD_M = 0.01


def _static(poses: list[Array | None], layout: Array) -> list[Array | None]:
    """Every frame gets the mean of the known poses (frames off it by more than
    ``STATIC_SPREAD_M`` at the ``layout`` points left out of it), unless too many are: moving
    cameras."""
    known = np.stack([p for p in poses if p is not None])

    def mean_of(selected: Array) -> Array:
        rotations = Rotation.from_matrix(selected[:, :3, :3])
        return make_transform(rotations.mean(), np.median(selected[:, :3, 3], axis=0))

    def strays(mean: Array) -> Array:
        expected = transform_points(mean, layout)
        return np.array([np.linalg.norm(transform_points(p, layout) - expected, axis=1).max() for p in known])

    stray = strays(mean_of(known))
    if np.percentile(stray, 90) > STATIC_SPREAD_M:
        return poses
    mean = mean_of(known[stray <= STATIC_SPREAD_M])
    return [mean] * len(poses)


def _base_corners(
    track: PartTrack, base_poses: list[Array | None], valid: NDArray[np.bool_]
) -> list[dict[int, Array]]:
    """The track's corners per frame in the base frame ({} where the part or the base is unseen):
    the triangulated ones, else (a pose from one camera's PnP) the layout moved by the pose: a
    door's last degrees are often seen by one camera only, and the arc without them is short."""
    seen: list[dict[int, Array]] = []
    for t, ok in enumerate(valid):
        if not ok:
            seen.append({})
            continue
        corners = track.corners[t] if t < len(track.corners) else {}
        if not corners:
            pose = _known(track.poses[t])
            corners = {i: transform_points(pose, c) for i, c in track.layout.items()}
        back = invert(_known(base_poses[t]))
        seen.append({i: transform_points(back, c) for i, c in corners.items()})
    return seen


def ground_truth_oksm(
    tracks: dict[str, PartTrack],
    base: str,
    recording_id: str,
    category: str,
    config: FitConfig | None = None,
    onset_share: float = 0.1,
    min_observed: int = 8,
    static_cameras: bool = True,
    evidence: JointEvidence | None = None,
    corner_scale_m: float | None = 0.002,
) -> tuple[OKSM, list[PartFit]]:
    """The OKSM of a recording in camera 1's frame at frame 0, joints in manipulation order.

    With ``static_cameras`` (a rig on tripods, as the recorder's), the base has one pose: the
    mean of its per-frame poses, so that markers entering and leaving the view do not jitter
    every part's motion, and frames where the hand hides the base still count. Should the
    base's markers stray beyond ``STATIC_SPREAD_M``, the cameras moved and the per-frame poses
    are kept. ``corner_scale_m``: the robust scale of the axis refinement on the marker corners
    (``corner_fit.refine_axis``); None keeps the pose fit's axis."""
    config = config or FitConfig(sigma_position=0.003, sigma_rotation=math.radians(1.5))
    evidence = evidence or JointEvidence()
    if base not in tracks:
        raise ValueError(f"no marker of the base part {base!r} was ever seen")
    base_poses = tracks[base].poses
    first_base = next((i for i, p in enumerate(base_poses) if p is not None), None)
    if first_base is None:
        raise ValueError(f"the base part {base!r} is never seen: no frame gives its pose from its markers")
    if static_cameras:
        base_poses = _static(base_poses, np.concatenate(list(tracks[base].layout.values())))
    frames = len(base_poses)
    camera_from_base = base_poses[first_base]
    assert camera_from_base is not None
    joints: list[tuple[int, Joint]] = []
    fits: list[PartFit] = []
    for name, track in sorted(tracks.items()):
        if name == base:
            continue
        valid = np.array(
            [b is not None and p is not None for b, p in zip(base_poses, track.poses, strict=True)]
        )
        if valid.sum() < min_observed:
            fits.append(PartFit(name, "unobserved", None, int(valid.sum()), {}))
            continue
        relative = np.stack(
            [invert(_known(base_poses[i])) @ _known(track.poses[i]) for i in np.flatnonzero(valid)]
        )
        fit = fit_pose_track(relative, config)
        if fit.model == "rigid":
            fits.append(
                PartFit(name, "rigid", None, int(valid.sum()), {str(k): v for k, v in fit.scores.items()})
            )
            continue
        best = fit.best
        assert best.direction is not None and best.position is not None
        states = np.zeros(frames)
        states[valid] = best.states
        states = _fill(states, valid)
        states -= states[0]
        span = float(np.abs(states).max())
        floor = math.radians(2.0) if best.model == "revolute" else 0.01
        if span < 2 * floor:  # barely moved while seen: noise a hinge or slider fitted, no joint
            fits.append(
                PartFit(name, "still", None, int(valid.sum()), {str(k): v for k, v in fit.scores.items()})
            )
            continue
        scores = {str(k): v for k, v in fit.scores.items()}
        doubt = evidence.doubt(fit, span)
        if doubt:
            fits.append(PartFit(name, best.model, None, int(valid.sum()), scores, doubt))
            continue
        moving = np.flatnonzero(np.abs(states) > max(onset_share * span, floor))
        onset = int(moving[0]) if moving.size else frames
        axis_direction, axis_point = best.direction, best.position
        if corner_scale_m is not None:
            corners = _base_corners(track, base_poses, valid)
            axis_direction, axis_point = refine_axis(
                best.model, best.direction, best.position, states, observations(corners), corner_scale_m
            )
        centroid = np.concatenate(list(track.layout.values())).mean(axis=0)  # layout frame
        anchor = transform_points(relative[0], centroid)  # base frame, first valid frame
        position = nearest_point_on_line(anchor, axis_point, axis_direction)
        direction = camera_from_base[:3, :3] @ axis_direction
        joint = Joint.with_unit_direction(
            type=best.model,
            direction=direction,
            position=transform_points(camera_from_base, position),
            states=states,
            limits=(float(states.min()), float(states.max())),
            link=name,
        )
        joints.append((onset, joint))
        fits.append(PartFit(name, best.model, onset, int(valid.sum()), scores))
    joints.sort(key=lambda item: item[0])
    return OKSM(recording_id, category, "recording", frames, tuple(j for _, j in joints)), fits
