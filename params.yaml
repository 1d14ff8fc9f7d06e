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
