# Each stage runs the same `peginhole` sub-command a user can run by hand.
# `PYTHONPATH=src python -m peginhole` imports the code of the copy the stage runs
# in (also inside `dvc exp run --queue` workspaces), never an installed copy.
stages:
  demos:
    cmd: PYTHONPATH=src python -m peginhole demos --params params.yaml --out data/raw
    deps:
      - src/peginhole/stages/demos.py
      - src/peginhole/demos
      - src/peginhole/task_space.py
      - src/peginhole/config.py
      - data/recordings
    params:
      - base.seed
      - parts
      - task_space
      - demos
    outs:
      - data/raw

  transforms:
    cmd: PYTHONPATH=src python -m peginhole transforms --params params.yaml --raw data/raw --out data/poses
    deps:
      - src/peginhole/stages/transforms.py
      - src/peginhole/maths/rigid_fit.py
      - src/peginhole/maths/se3.py
      - src/peginhole/maths/gaps.py
      - src/peginhole/demos/raw_io.py
      - src/peginhole/demos/rigid_bodies.py
      - data/raw
    params:
      - transforms
    outs:
      - data/poses/poses.parquet
      - data/poses/report.json:
          cache: false

  features:
    cmd: PYTHONPATH=src python -m peginhole features --poses data/poses/poses.parquet --out data/features
    deps:
      - src/peginhole/stages/features.py
      - src/peginhole/maths/features.py
      - src/peginhole/maths/se3.py
      - data/poses/poses.parquet
    outs:
      - data/features/geometric.parquet
      - data/features/cartesian.parquet

  align:
    cmd: PYTHONPATH=src python -m peginhole align --params params.yaml --features data/features --out data/aligned
    deps:
      - src/peginhole/stages/align.py
      - src/peginhole/skill/alignment.py
      - src/peginhole/skill/build.py
      - src/peginhole/maths/dtw.py
      - data/features/geometric.parquet
      - data/features/cartesian.parquet
    params:
      - align
      - method.use_alpha
    outs:
      - data/aligned/geometric.parquet
      - data/aligned/cartesian.parquet
      - data/aligned/paths.parquet
      - data/aligned/alignment.json:
          cache: false

  models:
    cmd: PYTHONPATH=src python -m peginhole models --params params.yaml --aligned data/aligned --out models
    deps:
      - src/peginhole/stages/models.py
      - src/peginhole/skill/model.py
      - src/peginhole/maths/promp.py
      - src/peginhole/maths/time_stages.py
      - data/aligned/geometric.parquet
      - data/aligned/cartesian.parquet
    params:
      - models
      - method.use_alpha
      - method.stage_cov_floor
      - parts.depth_m
    outs:
      - models/geometric.npz
      - models/geometric.json
      - models/cartesian.npz
      - models/cartesian.json

  model_figures:
    cmd: PYTHONPATH=src python -m peginhole model-figures --params params.yaml --aligned data/aligned --models models --out reports/figures
    deps:
      - src/peginhole/stages/model_figures.py
      - src/peginhole/reporting/figures.py
      - data/aligned/geometric.parquet
      - data/aligned/cartesian.parquet
      - models/geometric.npz
      - models/cartesian.npz
    params:
      - base.seed
    plots:
      - reports/figures/aligned_geometric.png:
          cache: false
      - reports/figures/aligned_cartesian.png:
          cache: false
      - reports/figures/promp_geometric.png:
          cache: false
      - reports/figures/promp_cartesian.png:
          cache: false

  check:
    cmd: PYTHONPATH=src python -m peginhole check --params params.yaml --features data/features --out reports/kinematic_check.json
    deps:
      - src/peginhole/stages/check.py
      - src/peginhole/control
      - src/peginhole/skill
      - src/peginhole/maths
      - data/features/geometric.parquet
      - data/features/cartesian.parquet
    params:
      - base.seed
      - parts.depth_m
      - task_space
      - method
      - align
      - models
      - control
      - check
    metrics:
      - reports/kinematic_check.json:
          cache: false

  augment:
    cmd: PYTHONPATH=src python -m peginhole augment --params params.yaml --models models --poses data/poses/poses.parquet --features data/features --out data/bc
    deps:
      - src/peginhole/stages/augment.py
      - src/peginhole/bc/datasets.py
      - src/peginhole/skill
      - src/peginhole/control
      - models/geometric.npz
      - models/geometric.json
      - models/cartesian.npz
      - models/cartesian.json
      - data/poses/poses.parquet
      - data/features/geometric.parquet
    params:
      - base.seed
      - task_space
      - augment
      - align
      - models
      - method
      - control
      - check.depth_tolerance_m
      - parts.depth_m
      - demos.rate_hz
      - sim.substeps
      - sim.time_step_s
    outs:
      - data/bc/exp_1.parquet
      - data/bc/exp_2.parquet
      - data/bc/exp_3.parquet
      - data/bc/exp_1_literal.parquet

  train:
    foreach: [exp_1, exp_2, exp_3, exp_1_literal]
    do:
      cmd: PYTHONPATH=src python -m peginhole train --params params.yaml --dataset data/bc/${item}.parquet --out models/policies/${item}
      deps:
        - src/peginhole/stages/train.py
        - src/peginhole/bc/policy.py
        - data/bc/${item}.parquet
      params:
        - base.seed
        - train
      outs:
        - models/policies/${item}/weights.pt
        - models/policies/${item}/policy.pt
        - models/policies/${item}/policy.json
      plots:
        - models/policies/${item}/curve.csv:
            cache: false
            x: epoch
            y: val_loss

  evaluate:
    foreach:
      exp_1: {controller: policy, source: models/policies/exp_1/weights.pt, representation: geometric, diameter: 0.02, reading: default}
      exp_2: {controller: policy, source: models/policies/exp_2/weights.pt, representation: cartesian, diameter: 0.02, reading: default}
      exp_3: {controller: policy, source: models/policies/exp_3/weights.pt, representation: geometric, diameter: 0.02, reading: default}
      exp_4: {controller: knowledge, source: models/geometric.npz, representation: geometric, diameter: 0.02, reading: default}
      exp_5: {controller: knowledge, source: models/cartesian.npz, representation: cartesian, diameter: 0.02, reading: default}
      gen_1: {controller: policy, source: models/policies/exp_1/weights.pt, representation: geometric, diameter: 0.01, reading: default}
      gen_2: {controller: policy, source: models/policies/exp_1/weights.pt, representation: geometric, diameter: 0.015, reading: default}
      exp_1_literal: {controller: policy, source: models/policies/exp_1_literal/weights.pt, representation: geometric, diameter: 0.02, reading: literal}
      exp_4_literal: {controller: knowledge, source: data/features/geometric.parquet, representation: geometric, diameter: 0.02, reading: literal}
    do:
      cmd: >-
        PYTHONPATH=src python -m peginhole evaluate --params params.yaml --name ${key}
        --controller ${item.controller} --source ${item.source}
        --representation ${item.representation} --diameter ${item.diameter}
        --reading ${item.reading} --out data/eval/${key} --metrics reports/eval/${key}.json
      deps:
        - src/peginhole/stages/evaluate.py
        - src/peginhole/sim
        - src/peginhole/control
        - src/peginhole/bc/policy.py
        - ${item.source}
      params:
        - base.seed
        - task_space
        - parts
        - sim
        - control
        - eval
        - method
        - align
        - models
      outs:
        - data/eval/${key}/episodes.parquet
        - data/eval/${key}/trajectories.parquet
      metrics:
        - reports/eval/${key}.json:
            cache: false

  report:
    cmd: PYTHONPATH=src python -m peginhole report --params params.yaml --metrics reports/eval --evaluations data/eval --figures reports/figures --out reports
    deps:
      - src/peginhole/stages/report.py
      - src/peginhole/reporting/report.py
      - reports/eval
      - data/eval
      - reports/figures/aligned_geometric.png
    params:
      - base.seed
    outs:
      - reports/report.md:
          cache: false
      - reports/report.html:
          cache: false
    metrics:
      - reports/success_table.json:
          cache: false
    plots:
      - reports/figures/evaluation/success_rates.png:
          cache: false
      - reports/figures/evaluation/rollouts.png:
          cache: false
      - reports/figures/evaluation/rollouts_generalisation.png:
          cache: false
