stages:
  # Joint fitting on real recorded tracks: the estimator that turns ArUco link poses into
  # ground-truth OKSMs, scored on doors and drawers whose class is known.
  fit_tracks:
    cmd: python stages/fit_tracks.py
    deps:
      - stages/fit_tracks.py
      - pipeline/fitting
      - ${fit_tracks.tracks_dir}
    params:
      - fit_tracks
    metrics:
      - ${fit_tracks.metrics}:
          cache: false
    outs:
      - ${fit_tracks.plot}

plots:
  - plots/fit_tracks/tracks.png
