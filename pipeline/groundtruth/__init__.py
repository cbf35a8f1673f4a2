"""Ground truth of recordings: stereo calibration, triangulated ArUco markers, link poses,
joint fits and the manipulation order, and their scores against the recorder's truth."""
