"""The recorder: a simulated dual-camera RGB-D rig in SAPIEN that records demonstrations of
objects carrying ArUco markers, and a ChArUco calibration sequence, as real rigs do."""
