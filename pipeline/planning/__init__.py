"""Using a predicted OKSM: Cartesian paths per joint, executed by a robot arm in SAPIEN."""
