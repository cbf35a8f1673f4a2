# One block per DVC stage; `dvc exp run -S block.key=value` overrides any of them.

realdata: ../shared/realdata   # the real data (PartNet-Mobility, tracks, robots): the only place naming it;
                               #   the paths into it below are relative to it

executor:
  # Where the fan-outs run (render, record, ground truth, planning, trainings). The outputs
  # do not depend on it, so no stage lists it: after a change, `dvc repro -f STAGE` reruns one.
  kind: processes              # processes: spawned on this machine; ray: Ray actors (pip install .[ray])
  address: null                # ray: null starts a local Ray; else the cluster (auto, ray://head:10001)
  workers: null                # ray: actors at once (null: the stage's workers, or the cluster's CPUs)
  retries: 2                   # ray: runs again an item whose worker died

fit_tracks:
  # Sturm's recorded tracks of real doors and drawers (TUM articulation stack); the
  # folder names give the joint class. Under `realdata`.
  tracks_dir: articulation_tracks/sturm_tum_articulation
  sigma_position: 0.005        # m, position noise floor of the likelihood
  sigma_rotation_deg: 2.0      # deg, orientation noise floor (pose tracks)
  outlier_ratio: 0.05          # prior share of outlier frames (uniform mixture component)
  min_revolute_sweep_deg: 20.0 # point tracks: a shorter arc is not evidence of a hinge
  seed: 0                      # RANSAC draws
  metrics: metrics/fit_tracks.json
  plot: plots/fit_tracks/tracks.png

render_sim:
  # Simulated demonstrations: procedural objects of the paper's seven categories and the
  # PartNet-Mobility objects under partnet_dirs at real sizes, rendered to 12-frame point clouds.
  # Every key: pipeline/sim/render_params.py.
  per_category:                # procedural samples (= objects) per category, split by split_ratios
    microwave: 100
    laptop: 100
    washing_machine: 100
    fridge: 100
    drawer: 100
    box: 100
    furniture: 24
  split_ratios: {train: 0.48, val: 0.06, test: 0.46}  # procedural, per category
  held_out: [furniture]        # procedural categories kept out of training (test only)
  partnet_dirs:                # folders searched for mobility.urdf; missing ones are skipped
    - partnet_mobility
    - partnet_mobility_kitchen
  partnet_split_ratios: {train: 0.6, val: 0.1, test: 0.3}  # by a hash of the object id
  partnet_split_salt: "7508"   # the hash's salt: the first that splits every seen category of the shared
                               #   objects in proportion (object_split.first_stratified_salt)
  partnet_unseen: [table]      # kept out of training whole: tables hold drawers and doors as storage
                               #   furniture does, on other frames; 13 objects, the most after storage furniture
  partnet_samples_per_object: {train: 18, val: 4, test: 4}  # many demonstrations of each training object
  partnet_real_size: true      # scaled to the sizes of pipeline/sim/real_size.py (PartNet's are unit scale)
  frames: 12                   # frames per demonstration (joints open one after another)
  points: 1024                 # points per frame after farthest-point sampling (open3d)
  presample: 4096              # random subset taken before farthest-point sampling (speed)
  width: 320                   # image size, pixels
  height: 240
  fovy_deg: 50.0               # vertical field of view
  shader: minimal              # SAPIEN camera shader: minimal or default (PBR, slower on software Vulkan: benchmarks/render.py)
  depth_noise:                 # sigma(z) = base + quadratic * (z - 0.4)^2, along the pixel ray
    base: 0.0012               # m
    quadratic: 0.0019          # m per m^2
    dropout: 0.01              # share of object pixels lost
  min_opening: 0.4             # smallest target opening, share of a joint's range
  max_joints: 3                # most joints per demonstration
  min_part_share: 0.02         # a moving part covers at least this share of the object's pixels, else another view
  object_attempts: 4           # PartNet: joints and order drawn again (next seed) when no view shows a moving part
  hand_in_cloud: true          # the hand proxy's points stay in the clouds (label -1), as a demonstrator's hand does in a recording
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
  per_category: 4              # sessions per category: 12, so that the recordings' test split holds 6
  formats: [ros1, ros2_sqlite3, ros2_mcap, mcap]  # cycled over the sessions
  layouts: [realsense, azure_kinect, zed, namespaced]  # camera drivers' topics and encodings, cycled too
  width: 640
  height: 480
  focal: 600.0                 # px
  baseline: 0.3                # m between the cameras
  distance_scale: 1.0          # rig distance, multiple of the one at which the object fills the image
  elevation_deg: [30.0, 45.0]  # range of the rig's angle above the horizontal
  elevation_by_category:       # categories whose rig stands lower or higher than that
    drawer: [15.0, 30.0]       #   low enough to see a lower drawer under the opened one above it
  rate_hz: 8.0                 # frames a second of both cameras: 10-16 frames per joint opening
  shader: minimal              # SAPIEN camera shader: minimal or default (PBR, slower on software Vulkan: benchmarks/record.py)
  calibration_views: 6         # board poses (3 frames each)
  marker_size_m: [0.04, 0.06]  # printed marker side drawn per session from [low, high], m (printed larger where a
                               #   part would have no marker both cameras decode); null: 36 px at the object
  markers_per_link: [2, 4]     # most markers on one part, drawn per session from [low, high]: as sparse as real rigs
  room: true                   # walls behind and beside the object, as in a kitchen: what a real rig also sees
  clutter: 2                   # boxes on the floor beside the object (with room)
  workers: 2                   # sessions recorded at once (processes); the logs do not depend on it
  seed: 0
  output: data/raw/sim         # session folders (recordings + rig.json)
  truth: data/truth/sim        # the recorder's truth: read only by score_groundtruth

ingest:
  folders: [data/raw/sim]      # session folders (with rig.json) are found under these
  camera_order: null           # the two found cameras by root (as `oksm inspect` lists them), camera 1 first; null: by root
  cameras: null                # null: found by structure; else [{image, depth, info}, {...}], camera 1 first
  pair_tolerance_ms: 10.0      # largest stamp gap between the cameras' frames of a pair
  strict: false                # true: a refused session fails the stage, and a damaged recording is refused
  salvage_min_share: 0.5       # a damaged recording (cut, a chunk failing its CRC) is read as far as it can be and
                               #   kept when this share of it was: its frames until the damage are a true record
  workers: 2                   # sessions at once (the frame tables do not depend on it)
  compression: {default: lz4, rgb: none}  # Parquet codecs of the frame tables: one (lz4, zstd, snappy, none)
                               #   or one per column; the colour images raw: lz4 saves little on them and paces the write
  output: data/frames
  metrics: metrics/ingest.json

groundtruth:
  frames: data/frames
  sigma_position: 0.003        # m, noise floor of the joint fits on marker poses
  sigma_rotation_deg: 1.5
  min_type_margin: 10.0        # BIC lead of a joint's type over the other; less: the part is uncertain,
                               #   left out of the OKSM (and its session out of the real shards)
  min_inlier_share: 0.6        # share of the part's frames its joint model must explain; less: uncertain
  max_travel_m: 1.0            # longest slider travel believed; a longer one is pose errors: uncertain
  corner_scale_m: 0.002        # each standing joint's axis refit on its marker corners (robust scale, m); null: off
  output: data/groundtruth
  pictures: plots/groundtruth  # a PNG per session: markers and axes on camera 1, states over time
  workers: 2                   # sessions at once (the results do not depend on it)

score_groundtruth:
  groundtruth: data/groundtruth
  truth: data/truth/sim
  metrics: metrics/groundtruth.json

shard_real:
  frames: data/frames
  groundtruth: data/groundtruth
  frames_per_sample: 12
  points: 1024
  split_ratios: {train: 0.4, val: 0.1, test: 0.5}  # over sessions: 5, 1 and 6 of the default 12
  seed: 0
  output: data/shards/real

train:
  # Pokenet and its baselines on the simulated shards (one DVC stage per model).
  models: [pokenet, gru, screwnet]  # gru: Pokenet with a GRU for the transformer; screwnet: ScrewNet for 3 joints
  data: data/shards/sim        # train split to learn, val split to pick the best epoch
  epochs: 76                   # 4864 steps of 16 over the 1011 training samples (288 procedural, 723 PartNet):
                               #   as many as the 25-minute budget on 2 cores leaves
  batch_size: 16
  encoder: [64, 64, 128]       # widths of the per-point MLP's layers (the last is the frame feature's), every model:
                               #   the per-point MLP is most of a training step (reports/experiments.md)
  points: 64                   # points per frame the model sees, a random subset of the shards' 1024: twice the
                               #   steps of 128 in the same minutes, and more steps beat more points (reports/experiments.md)
  motion_cues:                 # per model, the motion channels each point carries (architectures.with_motion):
    pokenet: [first, before]   #   first: offset from the nearest point of frame 0 (how far a part has come); before:
                               #   from that of the frame before (which part moves now: the order)
    gru: [first, before]       # the ablation keeps Pokenet's inputs
    screwnet: [first]          # with both cues (against the points seen) ScrewNet* took drawers' slides for vertical axes
  dense_cues: true             # every model: the cues measured against every point of a frame (the shards' 1024), not
                               #   the few it sees, whose spacing hides a drawer's slide and a frame's step (nearest.py)
  direction_shrink: 0.3        # Pokenet and the GRU: direction components under about this share of the length
                               #   pulled smoothly to zero (architectures.shrink_small_components), so that axes along the
                               #   object frame come out exact; 0 turns it off (evaluate.unshrunk scores without it)
  dropout: 0.0                 # Pokenet's transformer and the GRU between its layers: the augmentation and the
                               #   weight average regularise; each model trains the network it keeps
  ema_decay: 0.995             # the weights validated and kept are an exponential moving average of the trained
                               #   ones (torch AveragedModel; half-life 138 steps); 0: the raw weights
  learning_rate: 0.001         # AdamW peak, after a linear warm-up, then cosine decay
  weight_decay: 0.0001
  warmup_share: 0.05           # share of the steps spent warming up
  clip_norm: 1.0               # gradient clipping (global norm)
  cache_mb: 2000               # decoded shards kept in memory across epochs, per split: no Parquet decode each epoch
  seed: 0                      # weights, shuffle and augmentations
  workers: 3                   # models trained at once, each in its own process (1: one after another)
  threads: 1                   # torch threads of each training (0: one per core): one thread each gives the same
                               #   weights on any machine (with the AVX2 kernels of pipeline/kernels.py), and three
                               #   side by side beat one after another on 2 cores (benchmarks/train_workers.py)
  loss:                        # λ of each term (the paper's six, plus the type term)
    direction: 1.0
    position: 2.0              # twice the others: positions were the weaker half of the error
    order: 1.0
    dof: 1.0
    state: 1.0
    unit: 1.0
    type: 1.0
  augment:
    jitter: 0.005              # point noise, share of the object's radius
    dropout: 0.1               # largest share of points per frame replaced by copies of others
    rotate_deg: 5.0            # largest turn about the vertical (the input frame's z; labels turned too): the front's own uncertainty
    mirror: 0.5                # probability of a left-right mirror image (labels mirrored: a left hinge becomes a right one)
  output: models/sim           # models/sim/<model>/{model.pt, card.json, card.md}
  live: dvclive/train          # dvclive/train/<model>: curves for dvc plots

finetune:
  # Pokenet from the simulated shards, fine-tuned on the recordings' shards.
  init: models/sim/pokenet/model.pt
  data: data/shards/real
  replay: data/shards/sim      # its train split mixed into every step, so that what the init learnt stays in view
  replay_batch: 12             # samples of it per step (beside batch_size recordings); 0: the recordings alone
  epochs: 40
  batch_size: 4
  points: 64                   # as the sim model saw
  learning_rate: 0.0003
  weight_decay: 0.0001
  warmup_share: 0.05
  clip_norm: 1.0
  cache_mb: 2000               # as in train
  ema_decay: 0.0               # the raw weights: 40 epochs of two steps are too few to average over
  seed: 0
  loss: {direction: 1.0, position: 1.0, order: 1.0, dof: 1.0, state: 1.0, unit: 1.0, type: 1.0}
  augment: {jitter: 0.005, dropout: 0.1, rotate_deg: 5.0, mirror: 0.5}
  output: models/real/pokenet
  live: dvclive/finetune

evaluate:
  models:                      # name -> checkpoint, or a reference: "analytic" (joint fitting on the true
                               #   segmentation) or "frame_axes" (the true axes turned onto the object frame's: the
                               #   floor under a model exact along them)
    pokenet: models/sim/pokenet/model.pt
    pokenet_finetuned: models/real/pokenet/model.pt
    gru: models/sim/gru/model.pt
    screwnet: models/sim/screwnet/model.pt
    analytic: analytic
    frame_axes: frame_axes
  sim: data/shards/sim         # test split: partnet_test, partnet_unseen (from meta/info.json), sim_test, held_out
  real: data/shards/real       # test split: the recordings set
  held_out: [furniture]
  points: null                 # points per frame; null: as many as each model was trained on (analytic: 256)
  draws: 2                     # point subsets of each frame a model sees, its predictions combined (sign-aligned
                               #   means): a score owes less to the points drawn
  mirror: true                 # each subset also seen mirrored left to right (as training does half the time), the
                               #   prediction turned back and combined: two mirrored draws cost four plain ones and do better
  unshrunk: [pokenet, gru]     # also scored with the direction shrink and the refinement below off (<model>_unshrunk)
  # The refinement after the network (pipeline/refinement), every model but the _unshrunk ones:
  snap_deg: 30                 # a predicted direction this near an object-frame axis (degrees) put on it; hedges between
                               #   two axes stay as predicted; 0: none
  turn_check: true             # each predicted hinge put on the object axis its part turns about, by ICP of the part
                               #   through its frames; a one-joint one those do not tell, by the points' spread
  hinge_fit: true              # each predicted hinge line moved through the centre its part's moved points turn about
                               #   in its frames (ICP of where the part was onto where it has gone, from the predicted turn)
  workers: 2                   # processes refining the predictions side by side (the metrics do not depend on it)
  featured: pokenet            # the model drawn in the sample pictures
  metrics: metrics/evaluate    # <model>.json, what dvc metrics diff compares
  table: reports/results.md
  plots: plots/evaluate

plan:
  # Execution of predicted and true OKSMs by the paper's robot (Sawyer) in SAPIEN.
  data: data/shards/sim        # its test split's objects, rebuilt as rendered (PartNet ones at their size)
  model: models/sim/pokenet/model.pt
  per_category: 2              # procedural test objects per category (first by sample id)
  partnet_per_category: 12     # PartNet-Mobility test objects per category (seen and unseen), one sample each: all 32
  draws: 2                     # point subsets the model sees of each object, predictions combined (evaluate.draws)
  mirror: true                 # each also seen mirrored, as evaluate.mirror
  snap_deg: 30                 # directions this near an object-frame axis put on it, as evaluate.snap_deg
  turn_check: true             # each predicted hinge checked against the clouds, as evaluate.turn_check
  hinge_fit: true              # its line fitted to the clouds, as evaluate.hinge_fit
  robot:
    urdf: robots/sawyer/sawyer.urdf  # under realdata
    end_effector: right_gripper_tip
    home: [0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161, 0.0, 0.0]  # first IK seed
  step_deg: 1.0                # arc step of a revolute joint
  step_m: 0.01                 # line step of a prismatic joint
  target_deg: null             # opening of every revolute joint; null: the OKSM's demonstrated limit
  target_m: null               # opening of every prismatic joint (m); null: demonstrated limit
  success_share: 0.9           # share of the target opening that counts as opened
  max_deviation: 0.03          # m, largest planned-vs-handle deviation of a success
  adapt:                       # closed loop: the path ahead refitted to where the held handle goes
    refit_every: 2             #   waypoints between two refits
    min_travel: 0.005          #   m the held point goes before the first refit
    min_arc_deg: 3.0           #   arc a circle spans before it is taken as a hinge
    min_radius: 0.05           #   m, smallest hinge radius taken
    max_radius: 2.0            #   m, largest; a flatter path is a slide
    max_residual: 0.003        #   m RMS of the held points from an accepted circle or line
    give: 0.015                #   m of deviation before any refit: the plan is resisted, the hand pulls straight back
    stall_waypoints: 10        #   waypoints over which a held point moving under stall_travel has stopped
    stall_travel: 0.002        #   m; the mechanism is at its end and the hand stops
  pictures_per_joint: 6        # frames of one predicted execution per category
  shader: minimal              # SAPIEN camera shader of those pictures: minimal or default (PBR)
  workers: 2                   # objects executed side by side, one process each (the outcomes do not depend on it)
  metrics: metrics/plan.json
  report: reports/plan.md
  pictures: plots/plan

readme:
  # The README's results section, regenerated from this run's metrics.
  readme: README.md
  evaluate: metrics/evaluate   # <model>.json of the evaluate stage
  models: [pokenet, pokenet_unshrunk, pokenet_finetuned, gru, gru_unshrunk, screwnet, analytic, frame_axes]
  sets: [partnet_test, partnet_unseen, sim_test, held_out, recordings]
  featured: pokenet            # the model set against each other one, per category (as evaluate.featured)
  paired_set: partnet_test     #   on this test set (metrics/evaluate/paired_<featured>.json)
  plan: metrics/plan.json
  source_picture: plots/evaluate/sample_sim_test.png
  picture: reports/sample.png  # kept in git, so the README shows it
