stages:
  demos:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml demos --out data/raw
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/seeding.py
    - src/peginhole/task_space.py
    - src/peginhole/capture
    - src/peginhole/config
    - src/peginhole/demos
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/rigid_fit.py
    - src/peginhole/maths/se3.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/demos.py
    - data/recordings
    params:
    - base.seed
    - parts
    - task_space
    - demos
    outs:
    - data/raw
  transforms:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml transforms --raw data/raw --out data/poses
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/config
    - src/peginhole/demos/__init__.py
    - src/peginhole/demos/raw_io.py
    - src/peginhole/demos/rigid_bodies.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/gaps.py
    - src/peginhole/maths/rigid_fit.py
    - src/peginhole/maths/se3.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/transforms.py
    - data/raw
    params:
    - transforms
    outs:
    - data/poses/poses.parquet
    - data/poses/report.json:
        cache: false
  features:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml features --poses data/poses/poses.parquet --out data/features
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/config
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/se3.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/features.py
    - data/poses/poses.parquet
    params:
    - features
    outs:
    - data/features/geometric.parquet
    - data/features/cartesian.parquet
  demos_touch:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml demos-touch --recordings data/recordings_touch --out data/raw_touch
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/seeding.py
    - src/peginhole/task_space.py
    - src/peginhole/capture
    - src/peginhole/config
    - src/peginhole/demos
    - src/peginhole/demos/touch
    - src/peginhole/evaluation/__init__.py
    - src/peginhole/evaluation/executors.py
    - src/peginhole/evaluation/worker_cache.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/rigid_fit.py
    - src/peginhole/maths/se3.py
    - src/peginhole/sim/__init__.py
    - src/peginhole/sim/assets.py
    - src/peginhole/sim/quiet_import.py
    - src/peginhole/sim/world.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/demos.py
    - src/peginhole/stages/demos_touch.py
    params:
    - base.seed
    - parts
    - success
    - task_space
    - demos.rate_hz
    - demos.hover_min_m
    - demos.hover_max_m
    - demos.hesitations_max
    - demos.hesitation_min_s
    - demos.hesitation_max_s
    - demos.speed_variation
    - demos.tremor_pos_m
    - demos.tremor_rot_rad
    - demos.tremor_band_hz
    - demos.marker_noise_m
    - demos.occlusions_per_s
    - demos.occlusion_max_frames
    - demos.outlier_prob
    - demos.outlier_min_m
    - demos.outlier_max_m
    - demos.peg_marker_side_m
    - demos.peg_marker_offset_m
    - demos.hole_marker_side_m
    - demos.hole_marker_height_m
    - sim.control_rate_hz
    - sim.substeps
    - sim.solver_iterations
    - sim.contact_erp
    - sim.contact_breaking_threshold_m
    - sim.contact_processing_threshold_m
    - sim.contact_slop_m
    - sim.collision_margin_m
    - sim.hole_segments
    - sim.friction
    - touch.n_demos
    - touch.max_draws
    - touch.person
    - touch.coupling
    - touch.sensor
    outs:
    - data/recordings_touch
    - data/raw_touch
  transforms_touch:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml transforms --raw data/raw_touch --out data/poses_touch
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/config
    - src/peginhole/demos/__init__.py
    - src/peginhole/demos/raw_io.py
    - src/peginhole/demos/rigid_bodies.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/gaps.py
    - src/peginhole/maths/rigid_fit.py
    - src/peginhole/maths/se3.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/transforms.py
    - data/raw_touch
    params:
    - transforms
    outs:
    - data/poses_touch/poses.parquet
    - data/poses_touch/report.json:
        cache: false
  features_touch:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml features --poses data/poses_touch/poses.parquet --out data/features_touch
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/config
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/se3.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/features.py
    - data/poses_touch/poses.parquet
    params:
    - features
    outs:
    - data/features_touch/geometric.parquet
    - data/features_touch/cartesian.parquet
  touch_figures:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml touch-figures --poses data/poses_touch/poses.parquet --raw data/raw_touch --out reports/figures/touch_demos.png
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/seeding.py
    - src/peginhole/task_space.py
    - src/peginhole/capture
    - src/peginhole/config
    - src/peginhole/demos
    - src/peginhole/demos/touch
    - src/peginhole/evaluation/__init__.py
    - src/peginhole/evaluation/executors.py
    - src/peginhole/evaluation/worker_cache.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/rigid_fit.py
    - src/peginhole/maths/se3.py
    - src/peginhole/reporting/__init__.py
    - src/peginhole/reporting/touch_plots.py
    - src/peginhole/sim/__init__.py
    - src/peginhole/sim/assets.py
    - src/peginhole/sim/quiet_import.py
    - src/peginhole/sim/world.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/demos.py
    - src/peginhole/stages/demos_touch.py
    - src/peginhole/stages/touch_figures.py
    - data/poses_touch/poses.parquet
    - data/raw_touch
    params:
    - parts.clearance_m
    plots:
    - reports/figures/touch_demos.png:
        cache: false
  align:
    foreach: ${readings}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml align ${key} --features data/features --out data/aligned/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/schemas.py
      - src/peginhole/config
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/build.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/tables.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/align.py
      - data/features/geometric.parquet
      - data/features/cartesian.parquet
      params:
      - align
      - method
      - readings.${key}
      outs:
      - data/aligned/${key}
  models:
    foreach: ${readings}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml models ${key} --aligned data/aligned/${key} --out models/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/schemas.py
      - src/peginhole/config
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/tables.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/models.py
      - data/aligned/${key}
      params:
      - models
      - method
      - readings.${key}
      - parts.depth_m
      - features.cartesian_rotation
      outs:
      - models/${key}
  model_figures:
    foreach: ${readings}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml model-figures ${key} --aligned data/aligned/${key} --models models/${key} --out reports/figures/models/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/config
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/reporting/__init__.py
      - src/peginhole/reporting/model_plots.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/tables.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/model_figures.py
      - data/aligned/${key}
      - models/${key}
      params:
      - base.seed
      - models.n_basis
      plots:
      - reports/figures/models/${key}:
          cache: false
  check:
    foreach: ${readings}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml check ${key} --models models/${key} --out reports/check/${key}.json
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/config
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/check.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/rollout.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/check.py
      - models/${key}
      params:
      - base.seed
      - parts.depth_m
      - success.depth_tolerance_m
      - task_space
      - method
      - readings.${key}
      - control
      - check
      outs:
      - reports/check/${key}.json:
          cache: false
  augment:
    foreach: ${datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml augment ${key} --models models/${item.reading} --aligned data/aligned/${item.reading} --poses data/poses/poses.parquet --out data/bc/${key}.parquet
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/datasets.py
      - src/peginhole/config
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/rollout.py
      - src/peginhole/skill/tables.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/augment.py
      - models/${item.reading}
      - data/aligned/${item.reading}
      - data/poses/poses.parquet
      params:
      - base.seed
      - task_space
      - augment
      - method
      - readings.${item.reading}
      - control
      - success.depth_tolerance_m
      - parts.depth_m
      - sim.control_rate_hz
      - datasets.${key}
      outs:
      - data/bc/${key}.parquet
  train:
    foreach: ${datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml train --data data/bc/${key}.parquet --out models/policies/${key} --metrics reports/train/${key}.json --curves reports/train/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/bc/training.py
      - src/peginhole/config
      - src/peginhole/export/__init__.py
      - src/peginhole/export/policy.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/se3.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/train.py
      - data/bc/${key}.parquet
      params:
      - base.seed
      - train.hidden_layers
      - train.hidden_units
      - train.learning_rate
      - train.batch_size
      - train.eval_every
      - train.min_improvement
      - train.plateau_steps
      - train.patience
      - train.max_gradient_steps
      - train.val_fraction
      - train.seeds
      outs:
      - models/policies/${key}
      - reports/train/${key}.json:
          cache: false
      plots:
      - reports/train/${key}:
          cache: false
          x: step
          y: val_loss
  contact_models:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml contact-models --poses data/poses_touch/poses.parquet --features data/features_touch --out models/contact
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/actions.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/schemas.py
    - src/peginhole/config
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/dtw.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/promp.py
    - src/peginhole/maths/se3.py
    - src/peginhole/maths/time_stages.py
    - src/peginhole/skill/__init__.py
    - src/peginhole/skill/alignment.py
    - src/peginhole/skill/build.py
    - src/peginhole/skill/contact.py
    - src/peginhole/skill/knowledge.py
    - src/peginhole/skill/model.py
    - src/peginhole/skill/representations.py
    - src/peginhole/skill/tables.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/contact_models.py
    - data/poses_touch/poses.parquet
    - data/features_touch
    params:
    - contact_skill
    - align
    - models
    - method
    - readings.default
    - parts.depth_m
    - parts.peg_diameter_m
    outs:
    - models/contact
  augment_contact:
    foreach: ${contact_datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml augment-contact ${key} --models models/contact --poses data/poses_touch/poses.parquet --out data/bc/${key}.parquet
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/datasets.py
      - src/peginhole/config
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/contact_datasets.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/rollout.py
      - src/peginhole/skill/tables.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/augment.py
      - src/peginhole/stages/augment_contact.py
      - models/contact
      - data/poses_touch/poses.parquet
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - contact_skill
      - contact_augment
      - method
      - readings.default
      - contact_datasets.${key}
      outs:
      - data/bc/${key}.parquet
  train_contact:
    foreach: ${contact_datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml train --data data/bc/${key}.parquet --out models/policies/${key} --metrics reports/train/${key}.json --curves reports/train/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/bc/training.py
      - src/peginhole/config
      - src/peginhole/export/__init__.py
      - src/peginhole/export/policy.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/se3.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/train.py
      - data/bc/${key}.parquet
      params:
      - base.seed
      - train.hidden_layers
      - train.hidden_units
      - train.learning_rate
      - train.batch_size
      - train.eval_every
      - train.min_improvement
      - train.plateau_steps
      - train.patience
      - train.max_gradient_steps
      - train.val_fraction
      - train.seeds
      outs:
      - models/policies/${key}
      - reports/train/${key}.json:
          cache: false
      plots:
      - reports/train/${key}:
          cache: false
          x: step
          y: val_loss
  relabel_contact:
    foreach: ${dagger_datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml relabel-contact ${key} --models models/contact --policies models/policies/${item.base} --base data/bc/${item.base}.parquet --out data/bc/${key}.parquet
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/datasets.py
      - src/peginhole/bc/policy.py
      - src/peginhole/config
      - src/peginhole/control
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/contact_datasets.py
      - src/peginhole/evaluation/controllers.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/seeds.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/skill/rollout.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/relabel_contact.py
      - models/contact
      - models/policies/${item.base}
      - data/bc/${item.base}.parquet
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - contact_skill
      - contact_augment
      - method
      - readings.default
      - train.seeds
      - dagger_datasets.${key}
      outs:
      - data/bc/${key}.parquet
  train_dagger:
    foreach: ${dagger_datasets}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml train --data data/bc/${key}.parquet --out models/policies/${key} --metrics reports/train/${key}.json --curves reports/train/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/schemas.py
      - src/peginhole/seeding.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/bc/training.py
      - src/peginhole/config
      - src/peginhole/export/__init__.py
      - src/peginhole/export/policy.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/se3.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/train.py
      - data/bc/${key}.parquet
      params:
      - base.seed
      - train.hidden_layers
      - train.hidden_units
      - train.learning_rate
      - train.batch_size
      - train.eval_every
      - train.min_improvement
      - train.plateau_steps
      - train.patience
      - train.max_gradient_steps
      - train.val_fraction
      - train.seeds
      outs:
      - models/policies/${key}
      - reports/train/${key}.json:
          cache: false
      plots:
      - reports/train/${key}:
          cache: false
          x: step
          y: val_loss
  evaluate_policy:
    foreach: ${experiments.policy}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml evaluate ${key} --policies models/policies/${item.dataset} --out data/eval/${key} --metrics reports/eval/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/config
      - src/peginhole/control
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/controllers.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/seeds.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/summary.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/stats.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/evaluate.py
      - models/policies/${item.dataset}
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - eval.n_episodes
      - eval.control_modes
      - train.seeds
      - experiments.policy.${key}
      outs:
      - data/eval/${key}
      - reports/eval/${key}:
          cache: false
  evaluate_skill:
    foreach: ${experiments.skill}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml evaluate ${key} --models models/${item.reading} --out data/eval/${key} --metrics reports/eval/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/config
      - src/peginhole/control
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/controllers.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/seeds.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/summary.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/stats.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/evaluate.py
      - models/${item.reading}
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - eval.n_episodes
      - eval.control_modes
      - method
      - readings.${item.reading}
      - experiments.skill.${key}
      outs:
      - data/eval/${key}
      - reports/eval/${key}:
          cache: false
  evaluate_contact:
    foreach: ${experiments.contact}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml evaluate ${key} --models models/contact --out data/eval/${key} --metrics reports/eval/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/config
      - src/peginhole/control
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/controllers.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/seeds.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/summary.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/stats.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/evaluate.py
      - models/contact
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - eval.n_episodes
      - eval.control_modes
      - method
      - readings.default
      - contact_skill
      - experiments.contact.${key}
      outs:
      - data/eval/${key}
      - reports/eval/${key}:
          cache: false
  evaluate_reference:
    foreach: ${experiments.reference}
    do:
      cmd: PYTHONPATH=src python -m peginhole --params params.yaml evaluate ${key} --out data/eval/${key} --metrics reports/eval/${key}
      deps:
      - src/peginhole/__init__.py
      - src/peginhole/__main__.py
      - src/peginhole/actions.py
      - src/peginhole/artifacts.py
      - src/peginhole/cli.py
      - src/peginhole/errors.py
      - src/peginhole/interrupts.py
      - src/peginhole/reproducibility.py
      - src/peginhole/seeding.py
      - src/peginhole/task_space.py
      - src/peginhole/bc/__init__.py
      - src/peginhole/bc/policy.py
      - src/peginhole/config
      - src/peginhole/control
      - src/peginhole/evaluation/__init__.py
      - src/peginhole/evaluation/controllers.py
      - src/peginhole/evaluation/executors.py
      - src/peginhole/evaluation/runner.py
      - src/peginhole/evaluation/seeds.py
      - src/peginhole/evaluation/states.py
      - src/peginhole/evaluation/summary.py
      - src/peginhole/evaluation/worker_cache.py
      - src/peginhole/maths/__init__.py
      - src/peginhole/maths/dtw.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/stats.py
      - src/peginhole/maths/time_stages.py
      - src/peginhole/sim/__init__.py
      - src/peginhole/sim/assets.py
      - src/peginhole/sim/cell_kwargs.py
      - src/peginhole/sim/env.py
      - src/peginhole/sim/ft_sensor.py
      - src/peginhole/sim/quiet_import.py
      - src/peginhole/sim/world.py
      - src/peginhole/skill/__init__.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/contact.py
      - src/peginhole/skill/knowledge.py
      - src/peginhole/skill/model.py
      - src/peginhole/skill/representations.py
      - src/peginhole/stages/__init__.py
      - src/peginhole/stages/evaluate.py
      params:
      - base.seed
      - task_space
      - parts
      - success
      - sim
      - errors
      - sensor
      - control
      - eval.n_episodes
      - eval.control_modes
      - experiments.reference.${key}
      outs:
      - data/eval/${key}
      - reports/eval/${key}:
          cache: false
  robustness:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml robustness --models models --policies models/policies --out data/robustness --metrics reports/robustness.json --figure reports/figures/robustness.png --curves reports/robustness --comparisons reports/robustness_comparisons.json
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/actions.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/reproducibility.py
    - src/peginhole/seeding.py
    - src/peginhole/task_space.py
    - src/peginhole/bc/__init__.py
    - src/peginhole/bc/policy.py
    - src/peginhole/config
    - src/peginhole/control
    - src/peginhole/evaluation/__init__.py
    - src/peginhole/evaluation/controllers.py
    - src/peginhole/evaluation/executors.py
    - src/peginhole/evaluation/runner.py
    - src/peginhole/evaluation/seeds.py
    - src/peginhole/evaluation/states.py
    - src/peginhole/evaluation/summary.py
    - src/peginhole/evaluation/worker_cache.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/dtw.py
    - src/peginhole/maths/features.py
    - src/peginhole/maths/promp.py
    - src/peginhole/maths/se3.py
    - src/peginhole/maths/stats.py
    - src/peginhole/maths/time_stages.py
    - src/peginhole/reporting/__init__.py
    - src/peginhole/reporting/evaluation_plots.py
    - src/peginhole/reporting/units.py
    - src/peginhole/sim/__init__.py
    - src/peginhole/sim/assets.py
    - src/peginhole/sim/cell_kwargs.py
    - src/peginhole/sim/env.py
    - src/peginhole/sim/ft_sensor.py
    - src/peginhole/sim/quiet_import.py
    - src/peginhole/sim/world.py
    - src/peginhole/skill/__init__.py
    - src/peginhole/skill/alignment.py
    - src/peginhole/skill/contact.py
    - src/peginhole/skill/knowledge.py
    - src/peginhole/skill/model.py
    - src/peginhole/skill/representations.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/robustness.py
    # the artefacts of robustness.controllers (tests/test_dvc_deps.py checks them)
    - models/default
    - models/contact
    - models/policies/exp_1
    - models/policies/exp_3
    - models/policies/exp_6
    - models/policies/exp_6_dart
    - models/policies/exp_6_naive
    params:
    - base.seed
    - task_space
    - parts
    - success
    - sim
    - errors
    - sensor
    - control
    - train.seeds
    - eval.headline_mode
    - robustness
    - method
    - readings.default
    - contact_skill
    # the entries of robustness.controllers (tests/test_dvc_deps.py checks them)
    - experiments.policy.exp_1
    - experiments.policy.exp_3
    - experiments.skill.exp_4
    - experiments.reference.scripted
    - experiments.policy.exp_6
    - experiments.policy.exp_6_dart
    - experiments.contact.exp_6_skill
    - experiments.policy.exp_6_naive
    - experiments.reference.tap_and_step
    - experiments.reference.spiral
    - experiments.reference.tilted
    outs:
    - data/robustness
    - reports/robustness.json:
        cache: false
    - reports/robustness_comparisons.json:
        cache: false
    plots:
    - reports/figures/robustness.png:
        cache: false
    - reports/robustness:
        cache: false
        x: level
        y: success_rate
  report:
    cmd: PYTHONPATH=src python -m peginhole --params params.yaml report --evaluations data/eval --metrics reports/eval --figures reports/figures/models --train reports/train --check reports/check --robustness reports/robustness.json --robustness-figure reports/figures/robustness.png --robustness-comparisons reports/robustness_comparisons.json --touch-figure reports/figures/touch_demos.png --out reports
    deps:
    - src/peginhole/__init__.py
    - src/peginhole/__main__.py
    - src/peginhole/artifacts.py
    - src/peginhole/cli.py
    - src/peginhole/errors.py
    - src/peginhole/interrupts.py
    - src/peginhole/seeding.py
    - src/peginhole/config
    - src/peginhole/evaluation/__init__.py
    - src/peginhole/evaluation/summary.py
    - src/peginhole/maths/__init__.py
    - src/peginhole/maths/stats.py
    - src/peginhole/reporting/__init__.py
    - src/peginhole/reporting/evaluation_plots.py
    - src/peginhole/reporting/html.py
    - src/peginhole/reporting/report.py
    - src/peginhole/reporting/units.py
    - src/peginhole/stages/__init__.py
    - src/peginhole/stages/report.py
    - data/eval
    - reports/eval
    - reports/figures/models
    - reports/train
    - reports/check
    - reports/robustness.json
    - reports/figures/robustness.png
    - reports/robustness_comparisons.json
    - reports/figures/touch_demos.png
    params:
    - base.seed
    - datasets
    - contact_datasets
    - dagger_datasets
    - readings
    - experiments
    - train.seeds
    - eval.control_modes
    - eval.headline_mode
    - eval.headline_reason
    - report
    outs:
    - reports/report.md:
        cache: false
    - reports/report.html:
        cache: false
    - reports/success_table.json:
        cache: false
    - reports/comparisons.json:
        cache: false
    metrics:
    - reports/metrics.json:
        cache: false
    plots:
    - reports/figures/evaluation:
        cache: false
