# Every tunable number of the pipeline. SI units: metres, radians, seconds, hertz.
# Loaded into validated dataclasses (src/peginhole/config.py); a bad value fails
# before any stage does work.

base:
  seed: 20231109            # the one root of every random generator

parts:                      # SPEC §5: 20 mm peg, 12 mm mating depth, clearance < 0.5 mm
  peg_diameter_m: 0.020
  clearance_m: 0.0004       # diametral (hole diameter minus peg diameter)
  depth_m: 0.012
  peg_length_m: 0.060

task_space:                 # SPEC §5: initial states of demonstrations and evaluation
  offset_min_m: 0.0         # lateral tip offset from the hole axis, any azimuth
  offset_max_m: 0.015
  height_min_m: 0.005       # tip height above the mouth
  height_max_m: 0.030
  tilt_max_rad: 0.13962634015954636   # 8 degrees, about any horizontal axis; any spin

demos:
  source: synthetic         # or a folder of recorded CSVs + rigid_bodies.json (README)
  n_demos: 10
  rate_hz: 120.0            # capture rate
  duration_min_s: 4.0       # duration of the motion (holds and hesitations come on top)
  duration_max_s: 8.0
  hover_min_m: 0.002        # height above the mouth where the approach ends
  hover_max_m: 0.005
  hesitations_max: 2        # stops during the motion, 0..hesitations_max per demo
  hesitation_min_s: 0.2
  hesitation_max_s: 0.8
  speed_variation: 0.5      # std of the smooth random log-speed
  tremor_pos_m: 0.0001      # physiological tremor, std per axis
  tremor_rot_rad: 0.0017453292519943296   # 0.1 degree
  tremor_band_hz: [1.0, 12.0]
  marker_noise_m: 0.0003    # capture noise, std per coordinate
  occlusions_per_s: 0.3     # occlusion onsets per marker and second
  occlusion_max_frames: 6
  outlier_prob: 0.002       # fraction of frames with one marker displaced
  outlier_min_m: 0.005
  outlier_max_m: 0.02
  peg_marker_side_m: 0.06   # square of 4 markers on a plate behind the peg's tip
  peg_marker_offset_m: 0.07
  hole_marker_side_m: 0.08  # square of 4 markers on the hole block's top face
  hole_marker_height_m: 0.005

transforms:
  jump_threshold_m: 0.003     # a marker farther than this from its own median over
  jump_half_window: 3         #   +-jump_half_window frames is a ghost/swap: unseen
  outlier_threshold_m: 0.002  # a marker farther than this from the fit is rejected
  max_gap_frames: 12          # gaps up to this long are interpolated (slerp / linear)
  long_gap: drop              # longer gaps: drop the demonstration, or split it
  min_segment_frames: 120     # shorter pieces are dropped
  smoothing_window_s: 0.25    # SE(3) low-pass (Hann window width); 0 disables
  min_rank_ratio: 0.05        # visible markers with less spread count as collinear

method:                     # SPEC §4a readings; `peginhole check --reading literal` flips all
  use_alpha: false          # alpha in the DTW distance, stage likelihood and conditioning
  final_target: nominal     # last stage targets x=0, beta=0, z=-depth (paper: conditioned)
  clip_gain: true           # conditioning gain clipped to [0, 1] per dimension
  clip_magnitudes: true     # x and beta targets clipped at 0
  stage_cov_floor: 0.1      # smallest stage std, standardised units (paper: none)
  target: midpoint          # phase inside the next stage: midpoint or start
  stall_eps: 0.05           # increment below this fraction of a step: target one stage on
  max_back: 1               # controllers with history move back at most this many stages

align:
  n_points: 200             # N': points on phase [0, 1] after DTW
  metric: euclidean         # local DTW cost (Eq. 9); sqeuclidean as dtaidistance/tslearn

models:
  n_basis: 20               # RBFs per dimension
  basis_overlap: 0.7        # activation at half a centre spacing (movement_primitives' h)
  ridge: 1.0e-6             # lambda of the per-demo ridge regression
  weight_regulariser: 1.0e-8  # added to the weight covariance diagonal
  joint: false              # true: one weight covariance coupling all dimensions
  l_thre: 0.6               # Eq. 14 distance threshold (standardised units)
  t_thre: 0.1               # Eq. 14 phase-span threshold
  obs_var: 1.0e-4           # via-point observation variance (standardised units)

control:
  max_step_m: 0.001         # per control step, every controller
  max_step_rad: 0.008726646259971648   # 0.5 degree

check:                      # closed-loop kinematic check (perfect tracking, no contact)
  n_states: 300
  max_steps: 150
  insert_x_m: 0.0002        # clean insertion: x, beta below these at full depth
  insert_beta_rad: 0.005235987755982988  # 0.3 degree
  depth_tolerance_m: 0.0005
  entry_x_m: 0.0002         # misaligned entry: below the mouth with x or beta above these
  entry_beta_rad: 0.017453292519943295   # 1 degree

sim:                        # PyBullet cell (docs/simulation.md: the measurements behind these)
  controller: impedance     # impedance (Cartesian, at the tool centre) | position (IK, 0.1)
  obs_mode: pose            # pose (7 numbers) | pose_wrench (13: + contact wrench, hole frame)
  time_step_s: 0.001        # at 1.7 ms a centred zero-clearance peg entered 2-24 of 72 starts
  substeps: 17              # physics steps per control step (17 ms, about 59 Hz control)
  free_space_substeps: 8    # impedance, peg > 3 mm above the block: 8 x 2.125 ms (1.8x cheaper)
  free_space_clearance_m: 0.003  # a control step moves the tip at most about 2.2 mm
  solver_iterations: 100    # steady contact forces as at 300; first-impact step force 38 N vs 32 N
  contact_erp: 0.8
  contact_breaking_threshold_m: 0.002
  contact_slop_m: 1.0e-6    # PyBullet's 1e-5 let a zero-clearance peg slide in under 10 um overlap
  collision_margin_m: 5.0e-5  # 0.1 mm rounded the mouth into a lead-in: zero clearance entered
  hole_segments: 32         # 16 is 2.3x cheaper in contact, but zero clearance entered 4 of 72
  friction: 0.9               # dry steel; at 0.8 a centred zero-clearance peg slid in (0.1)
  ramp_fraction: 0.75       # set-point (joint-target) ramp: the first 13 of 17 physics steps
  position_gain: 0.3        # position mode only
  torque_scale: 1.0         # times the Panda's joint torque limits
  stiffness_pos_n_per_m: 4000.0     # K; only K / M0 matters: 28 rad/s
  stiffness_rot_nm_per_rad: 120.0   # the same 28 rad/s in rotation
  damping_ratio: 0.7        # blocked 1 mm/step push: 25 N steady (zeta 2: 63 N, over the limit)
  inertia_pos_kg: 5.0       # M0, the shaped inertia of F = Lambda M0^-1 [K e - D (v - v_d)]
  inertia_rot_kgm2: 0.15
  null_stiffness_nm_per_rad: 10.0   # null-space posture term
  null_damping_nms_per_rad: 6.3
  force_limit_n: 50.0       # on the control step's mean contact force (a filtered estimate)
  ik_iterations: 100
  ik_residual: 1.0e-6
  grasp_offset_m: 0.04      # tool centre (link 11) to the peg tip, along the peg axis
  max_steps: 200            # control steps per episode
  ik_error_m: 0.003         # free-space tracking error that counts as an IK failure
  workspace_lateral_m: 0.06
  workspace_height_m: 0.1
  workspace_below_bottom_m: 0.005   # tip this far below the bore's bottom: beside the block
  fault_penetration_m: 0.0005  # contact penetration that counts as a physics fault
  jam_steps: 15             # in contact without getting 0.1 mm deeper: a jam (keeps 40 of 43)

augment:                    # EXP_1 / EXP_2 knowledge datasets (EXP_3 uses the demonstrations)
  n_starts: 400             # seeded task-space start states, rolled out in closed loop
  max_steps: 150
  noisy_copies: 1           # perturbed copies per visited state, labelled at the copy
  noise_pos_m: 0.0005
  noise_rot_rad: 0.005

train:                      # BC MLP (SPEC §4); deterministic on the CPU for base.seed
  hidden_layers: 6
  hidden_units: 100
  learning_rate: 0.001
  batch_size: 512
  max_epochs: 100
  patience: 15              # early stopping on the validation loss
  val_fraction: 0.1
  threads: 2

eval:                       # PyBullet evaluation of EXP_1..EXP_5, Gen_1, Gen_2
  n_episodes: 500           # the paper's 500, the same seeded states for every experiment
  workers: 0                # worker processes, 0: all cores
