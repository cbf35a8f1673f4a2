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

render_sim:
  # Simulated demonstrations: procedural objects of the seven categories plus every
  # PartNet-Mobility object found under partnet_dirs, rendered to 12-frame point clouds.
  per_category:                # procedural samples (= objects) per category
    microwave: 24
    laptop: 24
    washing_machine: 24
    fridge: 24
    drawer: 24
    box: 24
    furniture: 24
  partnet_dirs:                # folders searched for mobility.urdf; missing ones are skipped
    - ../shared/realdata/partnet_mobility
  partnet_samples_per_object: 4
  split_ratios: {train: 0.8, val: 0.1, test: 0.1}  # procedural: per category; PartNet: per object
  held_out: [furniture]        # categories kept out of training (test only)
  frames: 12                   # frames per demonstration (joints open one after another)
  points: 1024                 # points per frame after farthest-point sampling (open3d)
  presample: 4096              # random subset taken before farthest-point sampling (speed)
  width: 320                   # image size, pixels
  height: 240
  fovy_deg: 50.0               # vertical field of view
  depth_noise:                 # sigma(z) = base + quadratic * (z - 0.4)^2, along the pixel ray
    base: 0.0012               # m
    quadratic: 0.0019          # m per m^2
    dropout: 0.01              # share of object pixels lost
  min_opening: 0.4             # smallest target opening, share of a joint's range
  max_joints: 3                # most joints per demonstration
  backend: auto                # auto (SAPIEN if a Vulkan device works, else Open3D), sapien, open3d
  workers: 2                   # render processes
  max_failure_ratio: 0.05      # the stage fails when more samples than this share fail
  seed: 0
  output: data/shards/sim
  pictures: plots/sim
  metrics: metrics/render_sim.json

record:
  # The recorder: SAPIEN demonstrations of procedural objects carrying ArUco markers, seen
  # by two RGB-D cameras, plus a ChArUco calibration sequence, written as real rigs write.
  categories: [microwave, box, drawer]
  per_category: 1              # sessions per category
  formats: [ros1, ros2_sqlite3, ros2_mcap, mcap]  # cycled over the sessions
  width: 640
  height: 480
  focal: 600.0                 # px
  baseline: 0.3                # m between the cameras
  distance_scale: 1.0          # rig distance, multiple of the one at which the object fills the image
  rate_hz: 15.0
  calibration_views: 8         # board poses (3 frames each)
  seed: 0
  output: data/raw/sim         # session folders (recordings + rig.json)
  truth: data/truth/sim        # the recorder's truth: read only by score_groundtruth

ingest:
  folders: [data/raw/sim]      # session folders (with rig.json) are found under these
  cameras: null                # null: found by message type; else [{image, depth, info}, {...}]
  pair_tolerance_ms: 10.0      # largest stamp gap between the cameras' frames of a pair
  strict: false                # true: a refused session fails the stage
  compression: lz4             # Parquet codec of the frame tables: lz4, zstd (smaller, slower) or none
  output: data/frames
  metrics: metrics/ingest.json

groundtruth:
  frames: data/frames
  sigma_position: 0.003        # m, noise floor of the joint fits on marker poses
  sigma_rotation_deg: 1.5
  output: data/groundtruth
  pictures: plots/groundtruth  # a PNG per session: markers and axes on camera 1, states over time

score_groundtruth:
  groundtruth: data/groundtruth
  truth: data/truth/sim
  metrics: metrics/groundtruth.json

shard_real:
  frames: data/frames
  groundtruth: data/groundtruth
  frames_per_sample: 12
  points: 1024
  split_ratios: {train: 0.6, val: 0.2, test: 0.2}  # over sessions
  seed: 0
  output: data/shards/real
