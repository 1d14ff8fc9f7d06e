# Every tunable number of the pipeline. SI units: metres, radians, seconds, hertz.
# Loaded into validated dataclasses (src/peginhole/config/); a bad value fails
# before any stage does work. docs/parameters.md explains each section.

base:
  seed: 20231109            # the one root of every random generator

parts:                      # the parts of the demonstrations and of the nominal cell
  peg_diameter_m: 0.020
  clearance_m: 0.0004       # diametral (hole diameter minus peg diameter)
  depth_m: 0.012
  peg_length_m: 0.060

success:                    # when a peg counts as inserted (simulation, check, augment)
  depth_tolerance_m: 0.0005   # tip within this of the full mating depth
  lateral_margin_m: 0.00005   # tip within the radial clearance plus this of the axis
  max_penetration_m: 0.0001   # no contact penetration above this during the episode

task_space:                 # initial states of demonstrations and evaluation
  offset_min_m: 0.0         # lateral tip offset from the hole axis, any azimuth
  offset_max_m: 0.015
  height_min_m: 0.005       # tip height above the mouth
  height_max_m: 0.030
  tilt_max_rad: 0.13962634015954636   # 8 degrees, about any horizontal axis; any spin

demos:
  source: synthetic         # or a folder of recordings (docs/capture.md)
  format: auto              # of the recordings: auto, project, c3d, motive, nexus
  label_map: null           # label map of the recordings (YAML), except for format project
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

touch:                      # the contact demonstrations: a recorded source of their own
  n_demos: 10               # successful contact demonstrations kept
  max_draws: 20             # at most this many drawn to get them (else an error)
  workers: 0                # simulation processes, 0: all cores (results do not depend on it)
  person:                   # the person finding the hole by feel (docs/touch-demonstrator.md)
    perception_lateral_max_m: 0.0015       # believed hole: lateral error up to this
    perception_tilt_max_rad: 0.05235987755982989   # and a tilt up to 3 degrees
    strategy_weights: [1.0, 1.0, 1.0]      # tilt, tap, spiral
    contact_force_n: 2.0                   # contact: felt force above, the tip stalled
    stall_speed_m_per_s: 0.002
    drop_m: 0.00025                        # drop: the tip this far below the contact height
    felt_time_constant_s: 0.02             # low-pass of the felt wrench
    reaction_min_s: 0.1                    # haptic reaction time
    reaction_max_s: 0.2
    press_min_n: 3.0                       # touch and tap press
    press_max_n: 6.0
    slide_press_min_n: 0.5                 # press while sliding
    slide_press_max_n: 1.0
    insert_press_n: 8.0
    max_lateral_lead_m: 0.003
    approach_speed_min_m_per_s: 0.02
    approach_speed_max_m_per_s: 0.05
    touch_speed_min_m_per_s: 0.005
    touch_speed_max_m_per_s: 0.01
    slide_speed_min_m_per_s: 0.0015
    slide_speed_max_m_per_s: 0.004
    insert_speed_min_m_per_s: 0.004
    insert_speed_max_m_per_s: 0.01
    turn_speed_rad_per_s: 0.2617993877991494   # 15 degrees/s
    tilt_min_rad: 0.06981317007977318          # 4 degrees
    tilt_max_rad: 0.13962634015954636          # 8 degrees
    tilt_backoff_min_m: 0.0025
    tilt_backoff_max_m: 0.0035
    step_min_m: 0.00015
    step_max_m: 0.0003
    tap_lift_min_m: 0.0003
    tap_lift_max_m: 0.0006
    dwell_min_s: 0.25
    dwell_max_s: 0.45
    spiral_pitch_min_m: 0.00025
    spiral_pitch_max_m: 0.00035
    spiral_speed_min_m_per_s: 0.003
    spiral_speed_max_m_per_s: 0.006
    lateral_admittance_m_per_ns: 0.002
    rotational_admittance_rad_per_nms: 2.0
    search_timeout_s: 15.0
    jam_timeout_s: 1.5
    max_attempts: 3
    max_duration_s: 60.0
    hold_end_min_s: 0.2
    hold_end_max_s: 0.5
  coupling:                 # the hand: a spring-damper of human-arm stiffness to the handle
    stiffness_pos_n_per_m: 800.0
    stiffness_rot_nm_per_rad: 3.0
    damping_ratio: 1.0
    hand_mass_kg: 0.15
    hand_inertia_kgm2: 0.0003
    handle_offset_m: 0.05   # the grasp, behind the tip on the axis
  sensor:                   # the F/T sensor in the handle and how the lab logs it
    rate_hz: 1000.0                        # logging rate
    position_m: [0.0, 0.0, -0.04]          # S's origin in P: 40 mm behind the tip
    quaternion: [0.0, 0.0, 0.25881904510252074, 0.9659258262890683]   # R_PS: 30 deg about z
    noise_force_n: 0.04                    # white noise std per reading and axis
    noise_torque_nm: 0.0005
    bias_force_n: 0.05                     # bias std per demonstration and axis
    bias_torque_nm: 0.0015
    force_unit: N                          # the units the log is written in
    torque_unit: N·mm
    clock_offset_s: 0.1                    # F/T minus capture clock, measured (label map)
    sync_error_max_s: 0.002                # residual sync error, uniform +-, not corrected

transforms:
  jump_threshold_m: 0.003     # a marker farther than this from its own median over
  jump_half_window: 3         #   +-jump_half_window frames is a ghost/swap: unseen
  outlier_threshold_m: 0.002  # a marker farther than this from the fit is rejected
  max_gap_frames: 12          # gaps up to this long are interpolated (slerp / linear)
  long_gap: drop              # longer gaps: drop the demonstration, or split it
  min_segment_frames: 120     # shorter pieces are dropped
  smoothing_window_s: 0.25    # SE(3) low-pass (Hann window width); 0 disables
  min_rank_ratio: 0.05        # visible markers with less spread count as collinear

features:
  cartesian_rotation: relative  # log(R0^T R); absolute: log(R) (a branch cut at alignment)

method:                     # the project's reading of the method (docs/readings.md)
  use_alpha: false          # alpha in the DTW distance, stage likelihood and conditioning
  final_target: nominal     # last stage targets x=0, beta=0, z=-depth (paper: conditioned)
  clip_gain: true           # conditioning gain clipped to [0, 1] per dimension
  clip_magnitudes: true     # x and beta targets clipped at 0
  stage_cov_floor: 0.1      # smallest stage std, standardised units (paper: none)
  target: midpoint          # phase inside the next stage: midpoint or start
  stall_eps: 0.05           # increment below this fraction of a step: target one stage on
  max_back: 1               # controllers with history move back at most this many stages

readings:                   # named overrides of `method`; align, models, check run per reading
  default: {}               # the project's reading
  literal:                  # the paper read literally
    use_alpha: true
    final_target: conditioned
    clip_gain: false
    clip_magnitudes: false
    stage_cov_floor: 0.0
    stall_eps: 0.0
    max_back: -1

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
  entry_x_m: 0.0002         # misaligned entry: below the mouth with x or beta above these
  entry_beta_rad: 0.017453292519943295   # 1 degree

sim:                        # PyBullet cell (docs/simulation.md: the measurements behind these)
  control_rate_hz: 60       # control steps per second (LeRobot and robot loops want an integer)
  substeps: 17              # physics steps per control step: 1 / 1020 s each (coarser lets a zero-clearance peg in)
  free_space_substeps: 8    # impedance, peg above free_space_clearance_m: fewer, longer steps
  free_space_clearance_m: 0.003  # more than one control step can move the peg
  solver_iterations: 100
  contact_erp: 0.8
  contact_breaking_threshold_m: 0.002
  contact_processing_threshold_m: 5.0e-5  # farther contact points are reported but not solved
  contact_slop_m: 1.0e-6    # keeps a zero-clearance peg out
  collision_margin_m: 5.0e-5  # larger margins round the mouth into a lead-in
  hole_segments: 32         # boxes in the bore's wall
  friction: 0.9             # dry steel
  ramp_fraction: 0.75       # the set-point ramps over this share of the physics steps
  position_gain: 0.3        # position mode only
  torque_scale: 1.0         # times the Panda's joint torque limits
  stiffness_pos_n_per_m: 4000.0     # K; only K / M0 matters
  stiffness_rot_nm_per_rad: 120.0   # the same K / M0 in rotation
  damping_ratio: 1.0        # critical damping
  inertia_pos_kg: 5.0       # M0, the shaped inertia of F = Lambda M0^-1 [K e - D (v - v_d)]
  inertia_rot_kgm2: 0.15
  null_stiffness_nm_per_rad: 10.0   # null-space posture term
  null_damping_nms_per_rad: 6.3
  force_limit_n: 50.0       # on the wrist sensor's force reading (sensor.window_s)
  ik_iterations: 100
  ik_residual: 1.0e-6
  grasp_offset_m: 0.04      # tool centre (link 11) to the peg tip, along the peg axis
  max_steps: 200            # control steps per episode
  ik_error_m: 0.003         # free-space tracking error that counts as an IK failure
  workspace_lateral_m: 0.06
  workspace_height_m: 0.1
  workspace_below_bottom_m: 0.005   # tip this far below the bore's bottom: beside the block
  fault_penetration_m: 0.0005  # contact penetration that counts as a physics fault
  jam_steps: 15             # steps in contact without getting 0.1 mm deeper: a jam

errors:                     # errors of a real cell (docs/simulation.md); 0: the ideal cell
  hole_lateral_m: 0.0       # estimated hole frame off sideways (random azimuth per episode)
  hole_tilt_rad: 0.0        # estimated hole frame tilted (random horizontal axis)
  hole_uniform_m: 0.0       # and uniform in +-this on each horizontal axis (IndustReal's model)
  state_noise_pos_m: 0.0    # per-step Gaussian noise on the observed tip position
  state_bias_pos_m: 0.0     # per-episode offset of the observed tip, this length, random direction
  state_noise_rot_rad: 0.0  # per-step Gaussian noise on the observed orientation
  grasp_lateral_m: 0.0      # peg offset in the gripper (random direction per episode)
  grasp_tilt_rad: 0.0       # peg tilted in the gripper

sensor:                     # the wrist F/T sensor the force limit and the wrench observation read
  window_s: 0.01            # a reading: the mean contact wrench over the last 10 ms (a 100 Hz sensor)
  noise_force_n: 0.0        # white noise per reading, std per axis
  noise_torque_nm: 0.0
  bias_force_n: 0.0         # per-episode bias, this magnitude in a random direction
  bias_torque_nm: 0.0

augment:                    # knowledge datasets: closed-loop roll-outs of the knowledge action
  n_starts: 400             # seeded task-space start states
  max_steps: 150
  noisy_copies: 1           # perturbed copies per visited state, labelled at the copy
  noise_pos_m: 0.0005
  noise_rot_rad: 0.005

contact_skill:              # the contact skill (EXP_6; docs/method.md): stage switches, then the arm's gait
  onset_m: 0.001            # a demonstration's approach starts where the tip has moved this far
  contact_force_n: 0.5      # wrist normal force above this: in contact (face)
  drop_m: 0.00025           # tip this far below the believed face: in the bore
  search_height_m: 0.0002   # out of contact below this: touch (come down hop_descent_m, the tap)
  descent_gain: 0.3         # approach: descend at most this fraction of the height above the face
  touch_step_m: 0.0001      #   but at least this
  hop_descent_m: 0.0003
  hop_step_m: 0.0003        # face: lateral step towards the expected hole, at most this
  min_lever_m: 0.002        # face: no step when the centre of pressure is this close to the axis
  press_n: 1.5              # face: the height regulated to press with this force
  press_gain_m_per_n: 2.0e-5
  press_step_m: 0.0002
  face_align_gain: 1.0      # face: turn this fraction of the way to the believed upright a step
  bore_step_m: 0.0003       # bore: descent per step, slower within bore_slow_zone_m of the bottom
  bore_slow_step_m: 0.0002
  bore_slow_zone_m: 0.001
  stop_short_m: 0.00025
  bore_force_n: 15.0        # bore: the descent slows with the contact force, stops at this
  lateral_admittance_m_per_n: 2.0e-5  # bore: move with the lateral force
  lateral_max_m: 0.0002
  rot_admittance_rad_per_nm: 0.2      # bore: turn with the torque about the tip
  mouth_depth_m: 0.003      # bore, the tip less than this deep: a rim resting on the face
  mouth_lever_fraction: 0.7 #   (centre of pressure beyond this fraction of the peg radius)
  mouth_step_m: 0.0001      #   steps the tip this far away from it (0: off; docs/method.md)

contact_augment:            # EXP_6's dataset: the contact skill rolled out in the cell under sampled errors
  n_starts: 1200            # training-stream start states, one roll-out each (400 before: docs/method.md)
  hole_lateral_max_m: 0.002 # per roll-out, uniform magnitudes up to these
  hole_tilt_max_rad: 0.05235987755982989   # 3 degrees
  state_bias_max_m: 0.0002
  state_noise_max_m: 0.0002
  noise_pos_m: 0.00015      # DART noise on the executed action (labels stay clean)
  noise_rot_rad: 0.0017453292519943296     # 0.1 degree

datasets:                   # the BC datasets `augment` builds and `train` fits, one per key
  exp_1: {labels: knowledge, representation: geometric, reading: default}
  exp_2: {labels: knowledge, representation: cartesian, reading: default}
  exp_3: {labels: demo_target, representation: geometric, reading: default}
  exp_1_literal: {labels: knowledge, representation: geometric, reading: literal}

contact_datasets:           # the contact path's BC datasets (`augment_contact`, `train_contact`), wrench in the state
  exp_6_dart: {labels: contact_rollout}   # the contact skill rolled out in the cell, DART noise (EXP_6's first round)
  exp_6_naive: {labels: demo_full_step}   # the 10 contact demonstrations, full steps along their path

dagger_datasets:            # DAgger (`relabel_contact`, `train_dagger`): a base's policies drive, the contact skill labels
  exp_6: {base: exp_6_dart}               # EXP_6: one round on the skill's roll-outs

train:                      # BC MLP (6 x 100, the paper) trained to convergence (docs/method.md)
  hidden_layers: 6
  hidden_units: 100
  learning_rate: 0.001      # Adam's, at the start
  batch_size: 512
  eval_every: 200           # validation loss every this many steps; the best checkpoint is kept
  min_improvement: 0.01     # a validation loss this much (relative) below the best is an improvement
  plateau_steps: 2000       # steps without one: the learning rate is halved
  patience: 6000            # steps without one: training stops
  max_gradient_steps: 60000 # the ceiling (the metrics say how often it stopped a run)
  val_fraction: 0.1         # of the roll-outs or demonstrations, held out whole
  seeds: 5                  # policies per dataset (seeds 0..seeds-1)
  workers: 0                # training processes, 0: one per seed

experiments:                # what `evaluate` runs; dvc.yaml expands each group with foreach
  policy:                   # BC policies of `datasets`, every seed
    exp_1:
      experiment: exp_1
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      description: geometric ProMP + BC
    exp_2:
      experiment: exp_2
      controller: policy
      dataset: exp_2
      representation: cartesian
      reading: default
      description: Cartesian ProMP + BC
    exp_3:
      experiment: exp_3
      controller: policy
      dataset: exp_3
      representation: geometric
      reading: default
      description: naive BC (demonstrations only)
    gen_1:
      experiment: gen_1
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      cell: {parts.peg_diameter_m: 0.010}
      description: EXP_1 policy, 10 mm peg
    gen_2:
      experiment: gen_2
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      cell: {parts.peg_diameter_m: 0.015}
      description: EXP_1 policy, 15 mm peg
    gen_fit_10:
      experiment: gen_fit
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      cell: {parts.peg_diameter_m: 0.010, parts.clearance_m: 0.000275}
      description: EXP_1 policy, 10 mm peg, clearance of the same fit class
    gen_fit_15:
      experiment: gen_fit
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      cell: {parts.peg_diameter_m: 0.015, parts.clearance_m: 0.000331}
      description: EXP_1 policy, 15 mm peg, clearance of the same fit class
    gen_depth_16:
      experiment: gen_depth
      controller: policy
      dataset: exp_1
      representation: geometric
      reading: default
      cell: {parts.depth_m: 0.016}
      description: EXP_1 policy, 20 mm peg, 16 mm mating depth
    exp_1_literal:
      experiment: exp_1
      controller: policy
      dataset: exp_1_literal
      representation: geometric
      reading: literal
      description: EXP_1, paper read literally
    exp_6:
      experiment: exp_6
      controller: policy
      dataset: exp_6
      obs_mode: pose_wrench
      description: contact-aware ProMP + BC (the contact skill rolled out in the cell)
    exp_6_dart:
      experiment: exp_6
      controller: policy
      dataset: exp_6_dart
      obs_mode: pose_wrench
      description: EXP_6 before DAgger (BC on the contact skill's roll-outs alone)
    exp_6_naive:
      experiment: exp_6
      controller: policy
      dataset: exp_6_naive
      obs_mode: pose_wrench
      description: naive BC on the 10 contact demonstrations, wrench in the state
    exp_6_lateral_1mm:
      experiment: exp_6
      controller: policy
      dataset: exp_6
      obs_mode: pose_wrench
      cell: {errors.hole_lateral_m: 0.001}
      description: EXP_6 policy, the hole's estimate 1 mm off sideways
  skill:                    # ProMP-only controllers of the skill models
    exp_4:
      experiment: exp_4
      controller: knowledge
      representation: geometric
      reading: default
      description: geometric ProMP alone, knowledge action every step
    exp_4_trajectory:
      experiment: exp_4
      controller: trajectory
      representation: geometric
      reading: default
      description: geometric ProMP alone, conditioned once, trajectory tracked
    exp_5:
      experiment: exp_5
      controller: knowledge
      representation: cartesian
      reading: default
      description: Cartesian ProMP alone, knowledge action every step
    exp_5_trajectory:
      experiment: exp_5
      controller: trajectory
      representation: cartesian
      reading: default
      description: Cartesian ProMP alone, conditioned once, trajectory tracked
    exp_4_literal:
      experiment: exp_4
      controller: knowledge
      representation: geometric
      reading: literal
      description: EXP_4, paper read literally
    exp_5_literal:
      experiment: exp_5
      controller: knowledge
      representation: cartesian
      reading: literal
      description: EXP_5, paper read literally
  contact:                  # the contact skill alone (models/contact)
    exp_6_skill:
      experiment: exp_6
      controller: contact
      obs_mode: pose_wrench
      description: contact skill alone, knowledge action every step
  reference:                # no learning: the cell is solvable, and the classical force-guided strategies
    scripted:
      experiment: scripted
      controller: scripted
      description: scripted align-and-descend reference
    tap_and_step:
      experiment: tap_and_step
      controller: strategy
      strategy: tap_and_step
      obs_mode: pose_wrench
      description: classical tap and step (hop away from the centre of pressure)
    spiral:
      experiment: spiral
      controller: strategy
      strategy: spiral
      obs_mode: pose_wrench
      description: classical spiral search, pressed lightly
    tilted:
      experiment: tilted
      controller: strategy
      strategy: tilted
      obs_mode: pose_wrench
      description: classical tilted approach, the leading rim catching the edge

eval:                       # PyBullet evaluation of every experiment
  control_modes: [impedance, position]   # every experiment is evaluated under each
  headline_mode: impedance  # the report's headline mode, and the robustness study's
  headline_reason: the paper's real robot ran under impedance control, and a Panda inserts under Cartesian impedance
  n_episodes: 500           # the paper's 500, the same seeded states for every experiment
  workers: 0                # worker processes, 0: all cores
  executor: process         # process (local pool) or dask (docs/cluster.md)
  scheduler: null           # dask: null for a local cluster on 127.0.0.1, or tcp://host:port

robustness:                 # each factor varied alone from the nominal cell, eval.headline_mode
  controllers: [exp_1, exp_3, exp_4, scripted, exp_6, exp_6_dart, exp_6_skill, exp_6_naive, tap_and_step, spiral, tilted]
  every_seed: [exp_1, exp_3, exp_6, exp_6_dart, exp_6_naive]   # every seed, the states of a point divided among them; others seed 0
  n_episodes: 200           # per point, the same states for every controller
  factors:                  # a dotted key of the cell (or keys joined by +): its levels, in the field's SI unit
    errors.hole_lateral_m: [0.0, 0.00025, 0.0005, 0.001, 0.0015, 0.002]
    errors.hole_uniform_m: [0.0, 0.001]
    errors.hole_tilt_rad: [0.0, 0.017453292519943295, 0.03490658503988659, 0.05235987755982989]
    errors.state_bias_pos_m+errors.state_noise_pos_m: [0.0, 0.0001, 0.0002, 0.0003]
    sensor.noise_force_n: [0.0, 0.25, 0.5]
    sensor.bias_force_n: [0.0, 1.0, 2.0]
    sensor.window_s: [0.005, 0.01, 0.02]
    sim.damping_ratio: [0.7, 1.0, 2.0]
    parts.clearance_m: [0.0001, 0.0002, 0.0004, 0.0008]
    sim.friction: [0.3, 0.6, 0.9]
    parts.peg_diameter_m: [0.010, 0.015, 0.020]
  factor_controllers:       # the controllers of a factor (default: all of controllers)
    errors.hole_lateral_m: &contact_rows [exp_1, exp_4, scripted, exp_6, exp_6_dart, exp_6_skill, exp_6_naive, tap_and_step, spiral, tilted]   # exp_6_dart: EXP_6 before its DAgger round
    errors.hole_uniform_m: *contact_rows
    errors.hole_tilt_rad: *contact_rows
    errors.state_bias_pos_m+errors.state_noise_pos_m: *contact_rows
    sensor.noise_force_n: &wrench_rows [exp_6, exp_6_skill, exp_6_naive, tap_and_step, spiral, tilted]   # the rows that read the wrench (the force limit reads the sensor's noise-free force)
    sensor.bias_force_n: *wrench_rows
    sensor.window_s: &force_rows [exp_1, exp_3, exp_4, scripted, exp_6, exp_6_skill, exp_6_naive, tap_and_step, spiral, tilted]
    sim.damping_ratio: *force_rows
    parts.clearance_m: &cell_rows [exp_1, exp_3, exp_4, scripted]
    sim.friction: *cell_rows
    parts.peg_diameter_m: *cell_rows
  compare:                  # paired tests at every level of every factor both run: a row against these
    exp_6: [exp_6_dart, exp_6_naive, tap_and_step, spiral, tilted, exp_1]

report:                     # what the report shows (reports/report.md)
  claims:                   # the paper's claims (its Sec. 5), tested by paired comparisons;
                            # margin (fixed before the run): the size the paper gives, in rate
    - {a: exp_1, b: exp_3, kind: better, margin: 0.10, text: "EXP_1 (geometric ProMP + BC) beats naive BC (EXP_3), only slightly (the paper: 'slightly inferior')"}
    - {a: exp_1, b: exp_2, kind: better, text: "EXP_1 beats Cartesian ProMP + BC (EXP_2)"}
    - {a: exp_1, b: exp_4, kind: better, text: "EXP_1 beats the geometric ProMP alone (EXP_4)"}
    - {a: exp_1, b: exp_5, kind: better, text: "EXP_1 beats the Cartesian ProMP alone (EXP_5)"}
    - {a: exp_4, b: exp_5, kind: same, margin: 0.10, text: "EXP_4 and EXP_5 have similar success rates (the paper: 'do not differ significantly')"}
  metrics: [exp_1, exp_2, exp_3, exp_4, exp_5, exp_6, exp_6_naive]   # DVC metrics (dvc exp show): their headline rates
  unranked: [gen_1, gen_2, gen_fit_10, gen_fit_15, gen_depth_16, scripted, exp_6_lateral_1mm, exp_6_dart]   # left out of the ranking
  rollouts: [exp_1, exp_2, exp_3, exp_1_literal, exp_4, exp_4_trajectory, exp_5, exp_5_trajectory, exp_4_literal, exp_5_literal]   # Fig. 10
  generalisation: [exp_1, gen_1, gen_2, gen_fit_10, gen_fit_15, gen_depth_16]   # Fig. 12
  contact_rollouts: [exp_6_skill, exp_6, exp_6_lateral_1mm, tap_and_step]   # under hole-pose error
  notes:                    # what a row tests, printed under the tables
    gen_1: "the paper's Gen_1: the same 0.4 mm clearance on a 10 mm peg, a looser fit; the skill and the policy never see the diameter, and the tip pose in the hole frame is the same for every diameter, so it tests little beyond EXP_1"
    gen_2: "the paper's Gen_2: as Gen_1 on a 15 mm peg"
    gen_fit_10: "a fit class scaled as ISO 286 scales it (the tolerance unit 0.45 D^(1/3) + 0.001 D of the size range: 0.275 mm at 10 mm for 0.4 mm at 20 mm), so the radial clearance shrinks with the peg: a test of the policy's precision on another part"
    gen_fit_15: "as gen_fit_10 at 15 mm: 0.331 mm"
    gen_depth_16: "a second mating depth, which the policy has never seen: it was trained to stop at 12 mm"
    exp_6_dart: "EXP_6's first round, an ablation: BC on the contact skill's own roll-outs (DART noise), before the DAgger round that EXP_6 adds (its policies drive, the skill labels what they visit)"
    exp_6_lateral_1mm: "EXP_6 where the robot believes the hole 1 mm from where it is (a random direction per episode): the contact skill's case, at the main table's 500 states; the robustness study has the whole curve"

