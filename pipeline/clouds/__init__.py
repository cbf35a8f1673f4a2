"""Point-cloud helpers that ground truth, simulation and prediction share: farthest-point
sampling, the pinhole camera, the floor plane, link colours and axes drawn on images."""
