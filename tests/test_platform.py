"""The set-up's promises about the platform: SAPIEN renders here, OpenCV is the headless 5.x."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

# Run in a child process: a Vulkan failure inside SAPIEN can crash the interpreter.
RENDER_PROBE = """
import json, numpy as np, sapien
scene = sapien.Scene()
scene.add_ground(0.0)
camera = scene.add_camera("probe", 64, 48, 1.0, 0.01, 10.0)
camera.set_entity_pose(sapien.Pose([-1.0, 0.0, 0.5], [0.9659, 0.0, 0.2588, 0.0]))  # 30 deg down
scene.update_render()
camera.take_picture()
position = camera.get_picture("Position")
print(json.dumps({"shape": list(position.shape), "finite": bool(np.isfinite(position[..., :3]).all()),
                  "seen": int((position[..., 3] < 1).sum())}))
"""


def test_sapien_renders_a_position_picture() -> None:
    result = subprocess.run([sys.executable, "-c", RENDER_PROBE], capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        message = f"SAPIEN could not render (is the Vulkan driver set up?): {result.stderr[-600:]}"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    picture = json.loads(result.stdout.strip().splitlines()[-1])
    assert picture["shape"] == [48, 64, 4]
    assert picture["finite"] and picture["seen"] > 0  # the ground is in view


def test_opencv_is_headless_with_aruco() -> None:
    import cv2

    assert cv2.__version__.startswith("5.")
    assert hasattr(cv2, "aruco") and hasattr(cv2.aruco, "ArucoDetector")
    # The headless build: sapien's opencv-python (GUI) must not have overwritten cv2.
    gui = cv2.getBuildInformation().split("GUI:")[1].split("\n")[0].strip()
    assert gui == "NONE"
