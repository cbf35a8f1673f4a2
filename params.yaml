# One block per DVC stage; `dvc exp run -S block.key=value` overrides any of them.

fit_tracks:
  # Sturm's recorded tracks of real doors and drawers (TUM articulation stack); the
  # folder names give the joint class. Relative to the repository root.
  tracks_dir: ../shared/realdata/articulation_tracks/sturm_tum_articulation
  sigma_position: 0.005        # m, position noise floor of the likelihood
  sigma_rotation_deg: 2.0      # deg, orientation noise floor (pose tracks)
  outlier_ratio: 0.05          # prior share of outlier frames (uniform mixture component)
  min_revolute_sweep_deg: 20.0 # point tracks: a shorter arc is not evidence of a hinge
  seed: 0                      # RANSAC draws
  metrics: metrics/fit_tracks.json
  plot: plots/fit_tracks/tracks.png
