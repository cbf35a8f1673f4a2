stages:
  # Joint fitting on real recorded tracks: the estimator that turns ArUco link poses into
  # ground-truth OKSMs, scored on doors and drawers whose class is known.
  fit_tracks:
    cmd: python stages/fit_tracks.py
    deps:
      - stages/fit_tracks.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/fitting
      - pipeline/geometry
      - pipeline/oksm
      - pipeline/scoring
      - pipeline/shards
      - ${realdata}/${fit_tracks.tracks_dir}
    params:
      - realdata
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
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/splits.py
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/clouds
      - pipeline/geometry
      - pipeline/oksm
      - pipeline/scoring
      - pipeline/shards
      - pipeline/sim
      - ${realdata}/${render_sim.partnet_dirs[0]}
      - ${realdata}/${render_sim.partnet_dirs[1]}
    params:
      - render_sim
    metrics:
      - ${render_sim.metrics}:
          cache: false
    outs:
      - ${render_sim.output}
      - ${render_sim.pictures}

  # The recorder: default raw logs (ROS 1, ROS 2 sqlite3 / MCAP, plain MCAP) and their truth.
  record:
    cmd: python stages/record.py
    deps:
      - stages/record.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/calibration
      - pipeline/geometry
      - pipeline/oksm
      - pipeline/recordings
      - pipeline/shards
      - pipeline/sim
      - pipeline/simrig
    params:
      - record
    outs:
      - ${record.output}
      - ${record.truth}

  # Streaming ingest of every session: cameras found, decoded, paired -> frame tables.
  ingest:
    cmd: python stages/ingest.py
    deps:
      - stages/ingest.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/geometry
      - pipeline/oksm
      - pipeline/recordings
      - pipeline/scoring
      - pipeline/shards
      - ${ingest.folders[0]}
    params:
      - ingest
    metrics:
      - ${ingest.metrics}:
          cache: false
    outs:
      - ${ingest.output}

  # Marker ground truth: ChArUco extrinsics, triangulation, part tracks, joint fits, order.
  groundtruth:
    cmd: python stages/groundtruth.py
    deps:
      - stages/groundtruth.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/calibration
      - pipeline/clouds
      - pipeline/fitting
      - pipeline/geometry
      - pipeline/groundtruth
      - pipeline/oksm
      - pipeline/recordings
      - pipeline/shards
      - ${groundtruth.frames}
    params:
      - groundtruth
    outs:
      - ${groundtruth.output}
      - ${groundtruth.pictures}

  # The ground truth scored against the recorder's truth (simulated sessions only).
  score_groundtruth:
    cmd: python stages/score_groundtruth.py
    deps:
      - stages/score_groundtruth.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/calibration
      - pipeline/geometry
      - pipeline/groundtruth
      - pipeline/oksm
      - pipeline/scoring
      - pipeline/shards
      - ${score_groundtruth.groundtruth}
      - ${score_groundtruth.truth}
    params:
      - score_groundtruth
    metrics:
      - ${score_groundtruth.metrics}:
          cache: false

  # Recordings as sequence samples with their ground truth.
  shard_real:
    cmd: python stages/shard_real.py
    deps:
      - stages/shard_real.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/splits.py
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/clouds
      - pipeline/geometry
      - pipeline/groundtruth
      - pipeline/oksm
      - pipeline/recordings
      - pipeline/shards
      - ${shard_real.frames}
      - ${shard_real.groundtruth}
    params:
      - shard_real
    outs:
      - ${shard_real.output}

  # Every model of train.models, train.workers at a time (one stage: dvc repro runs stages one
  # after another, and on 2 cores three trainings side by side are the faster way).
  train_sim:
    cmd: python stages/train_sim.py
    deps:
      - stages/train_sim.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/geometry
      - pipeline/networks
      - pipeline/shards
      - pipeline/training
      - ${train.data}
    params:
      - train
    outs:
      - ${train.output}
      - ${train.live}:
          cache: false

  finetune:
    cmd: python stages/finetune.py
    deps:
      - stages/finetune.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/geometry
      - pipeline/networks
      - pipeline/shards
      - pipeline/training
      - ${finetune.init}
      - ${finetune.data}
      - ${finetune.replay}
    params:
      - finetune
    outs:
      - ${finetune.output}
      - ${finetune.live}:
          cache: false

  evaluate:
    cmd: python stages/evaluate.py
    deps:
      - stages/evaluate.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/clouds
      - pipeline/evaluation
      - pipeline/fitting
      - pipeline/geometry
      - pipeline/networks
      - pipeline/oksm
      - pipeline/refinement
      - pipeline/scoring
      - pipeline/shards
      - pipeline/sim
      - pipeline/training
      - pipeline/workers
      - ${train.output}/pokenet
      - ${train.output}/gru
      - ${train.output}/screwnet
      - ${finetune.output}
      - ${evaluate.sim}
      - ${evaluate.real}
    params:
      - evaluate
    outs:
      - ${evaluate.plots}
      - ${evaluate.table}:
          cache: false
    metrics:
      - ${evaluate.metrics}:
          cache: false

  plan:
    cmd: python stages/plan.py
    deps:
      - stages/plan.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/schemas
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/workers
      - pipeline/clouds
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/test_objects.py
      - pipeline/geometry
      - pipeline/networks
      - pipeline/oksm
      - pipeline/planning
      - pipeline/refinement
      - pipeline/scoring
      - pipeline/shards
      - pipeline/sim
      - pipeline/training
      - ${plan.model}
      - ${plan.data}
      - ${realdata}/${plan.robot.urdf}
    params:
      - realdata
      - plan
    outs:
      - ${plan.pictures}
      - ${plan.report}:
          cache: false
    metrics:
      - ${plan.metrics}:
          cache: false

  readme:
    cmd: python stages/readme.py
    deps:
      - stages/readme.py
      - pipeline/__init__.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/params.py
      - pipeline/stage.py
      - pipeline/vulkan.py
      - pipeline/evaluation
      - ${readme.evaluate}
      - ${readme.plan}
      - ${readme.source_picture}
    params:
      - readme
    outs:
      - ${readme.picture}:
          cache: false
      - ${readme.readme}:
          cache: false
          persist: true  # the stage rewrites its results section only

plots:
  - plots/fit_tracks/tracks.png
  - plots/sim/
  - plots/groundtruth/
  - plots/evaluate/
  - plots/plan/
  - dvclive/train/pokenet/plots/metrics:
      x: step
  - dvclive/train/gru/plots/metrics:
      x: step
  - dvclive/train/screwnet/plots/metrics:
      x: step
  - dvclive/finetune/plots/metrics:
      x: step
