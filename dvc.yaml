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

  # Simulated demonstrations: procedural objects of the seven categories and the PartNet-
  # Mobility objects on disk, rendered in SAPIEN to 12-frame point clouds, sharded to Parquet.
  render_sim:
    cmd: python stages/render_sim.py
    deps:
      - stages/render_sim.py
      - pipeline/sim
      - pipeline/shards
      - schemas/sequence.v1.json
      - schemas/oksm.v1.json
      - ${render_sim.partnet_dirs[0]}
    params:
      - render_sim
    metrics:
      - ${render_sim.metrics}:
          cache: false
    outs:
      - ${render_sim.output}
      - ${render_sim.pictures}

plots:
  - plots/fit_tracks/tracks.png
  - plots/sim/
