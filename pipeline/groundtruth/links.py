"""Each part's rigid pose per frame from its markers.

A part's marker layout is learnt from the recording itself: its frame has camera 1's axes
and its origin at the markers' centroid when two of them are first seen together; markers
first seen later join the layout once the part's pose is known. A pose is a rigid fit
(Kabsch, scipy) of the layout to the triangulated corners, refitted without markers whose
corners sit off the fit (outliers); where that is impossible but one camera sees two of
the part's markers, PnP on that camera gives it, the planar ambiguity resolved against the
part's last pose (``pnp``); otherwise the frame is a gap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert, make_transform, rigid_fit, transform_points
from pipeline.groundtruth.pnp import single_camera_pose
from pipeline.groundtruth.triangulate import FrameMarkers, StereoCameras, fit_points

Array = NDArray[np.float64]


@dataclass
class PartTrack:
    """A part's layout and its poses (camera1_from_layout) per frame; None where unseen."""

    name: str
    layout: dict[int, Array] = field(default_factory=dict)
    poses: list[Array | None] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)
    corners: list[dict[int, Array]] = field(default_factory=list)
    """Per frame, the triangulated corners (camera 1) of the markers its stereo pose was fitted to."""


def track_parts(
    frames: list[FrameMarkers],
    parts: dict[int, str],
    cameras: StereoCameras,
    outlier_m: float = 0.004,
    refinements: int = 2,
) -> dict[str, PartTrack]:
    """Tracks of every part named in ``parts`` (marker id -> part) over ``frames``.

    After a first pass the layout is re-estimated as the mean of every frame's corners carried
    into the layout frame by that frame's pose, and the poses are fitted again
    (``refinements`` times): a layout learnt from one noisy frame would bias every pose.
    """
    tracks = {
        name: _track(frames, parts, cameras, outlier_m, name, None) for name in sorted(set(parts.values()))
    }
    for _ in range(refinements):
        for name, track in tracks.items():
            collected: dict[int, list[Array]] = {}
            for frame, pose in zip(frames, track.poses, strict=True):
                if pose is None:
                    continue
                back = invert(pose)
                for marker_id, corners in frame.points.items():
                    if parts.get(marker_id) == name:
                        collected.setdefault(marker_id, []).append(transform_points(back, corners))
            layout = {i: np.mean(v, axis=0) for i, v in collected.items() if len(v) >= 2}
            if layout:
                tracks[name] = _track(frames, parts, cameras, outlier_m, name, layout)
    return tracks


def _track(
    frames: list[FrameMarkers],
    parts: dict[int, str],
    cameras: StereoCameras,
    outlier_m: float,
    name: str,
    layout: dict[int, Array] | None,
) -> PartTrack:
    track = PartTrack(name, dict(layout) if layout else {})
    for frame in frames:
        seen = {i: c for i, c in frame.points.items() if parts.get(i) == name}
        pose, source, used = _pose(track, seen, frame, parts, name, cameras, outlier_m)
        if pose is None and not track.layout and len(seen) >= 2:
            track.layout, pose = _centred(seen)  # first sight of two markers defines the layout frame
            source, used = "layout", seen
        if pose is not None and source == "stereo" and sum(i in track.layout for i in seen) >= 2:
            for marker_id, corners in seen.items():
                if marker_id not in track.layout:
                    track.layout[marker_id] = transform_points(invert(pose), corners)
        track.poses.append(pose)
        track.sources.append(source)
        track.corners.append(used)
    if not track.layout:  # never two markers at once: fall back to one
        first = next((f for f in frames if any(parts.get(i) == name for i in f.points)), None)
        if first is not None:
            track.layout, _ = _centred({i: c for i, c in first.points.items() if parts.get(i) == name})
            return _track(frames, parts, cameras, outlier_m, name, track.layout)
    return track


def _centred(seen: dict[int, Array]) -> tuple[dict[int, Array], Array]:
    """A layout of ``seen`` (camera-1 corners) in a frame at their centroid with camera 1's axes.

    The origin sits on the part, so pose noise in rotation does not swing it about (a frame
    at the camera, metres away, would turn small rotation errors into large translations).
    """
    centroid = np.concatenate(list(seen.values())).mean(axis=0)
    return {i: c - centroid for i, c in seen.items()}, make_transform(np.eye(3), centroid)


def _last_pose(track: PartTrack) -> tuple[Array | None, int]:
    """The track's last pose and how many frames ago it was (None, 0 before the first)."""
    for back, pose in enumerate(reversed(track.poses), start=1):
        if pose is not None:
            return pose, back
    return None, 0


def _pose(
    track: PartTrack,
    seen: dict[int, Array],
    frame: FrameMarkers,
    parts: dict[int, str],
    name: str,
    cameras: StereoCameras,
    outlier_m: float,
) -> tuple[Array | None, str, dict[int, Array]]:
    """The part's pose in ``frame``, where it came from, and the triangulated corners it fits."""
    known = [i for i in seen if i in track.layout]
    if known:
        ids = list(known)
        for _ in range(3):
            source = np.concatenate([track.layout[i] for i in ids])
            target = np.concatenate([seen[i] for i in ids])
            if len(ids) == 1 and len(source) < 4:
                break
            pose, residual = rigid_fit(source, target)
            worst = residual.reshape(len(ids), 4).max(axis=1)
            if worst.max() <= outlier_m or len(ids) == 1:
                seen_by = [np.concatenate([view[i] for i in ids]) for view in frame.pixels]
                used = {i: seen[i] for i in ids}
                return fit_points(source, (seen_by[0], seen_by[1]), cameras, pose), "stereo", used
            ids = [i for i, w in zip(ids, worst, strict=True) if w <= outlier_m] or [
                ids[int(np.argmin(worst))]
            ]
    guess, frames_since = _last_pose(track)
    for camera, pixels in enumerate(frame.pixels):  # one camera alone: PnP on the layout
        ids = [i for i in pixels if parts.get(i) == name and i in track.layout]
        if len(ids) >= 2:
            object_points = np.concatenate([track.layout[i] for i in ids])
            image_points = np.concatenate([pixels[i] for i in ids])
            K, d = (cameras.K1, cameras.d1) if camera == 0 else (cameras.K2, cameras.d2)
            to_camera = np.eye(4) if camera == 0 else cameras.camera2_from_camera1
            found = single_camera_pose(
                object_points, image_points, K, d, None if guess is None else to_camera @ guess, frames_since
            )
            if found is not None:
                return invert(to_camera) @ found, f"pnp{camera + 1}", {}
    return None, "gap", {}
