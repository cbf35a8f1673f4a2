"""Geometry shared by fitting, metrics and rendering: lines, axes and rigid transforms."""

from pipeline.geometry.lines import (
    axis_angle_deg,
    nearest_point_on_line,
    point_line_distance,
    unit,
)
from pipeline.geometry.transforms import (
    gravity_frame,
    gravity_rotation,
    invert,
    make_transform,
    rigid_fit,
    rotation_about_axis,
    transform_points,
)

__all__ = [
    "axis_angle_deg",
    "gravity_frame",
    "gravity_rotation",
    "invert",
    "make_transform",
    "nearest_point_on_line",
    "point_line_distance",
    "rigid_fit",
    "rotation_about_axis",
    "transform_points",
    "unit",
]
