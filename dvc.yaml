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
