# Label map: which label of your capture files is which marker of rigid_bodies.json.
# This one fits the default rigid bodies (four markers m1-m4 on each part) of a
# Vicon setup whose subjects are named "Peg" and "Block", with markers M1-M4.
#
# up_axis: the capture's vertical axis, y (Motive's default) or z (Vicon, C3D).
# Y-up captures are rotated into z-up coordinates, (x, y, z) -> (x, -z, y).
# Leave it out to take each file's own default (Motive y, Vicon/C3D z).
up_axis: z

bodies:
  peg:                      # marker of bodies.peg in rigid_bodies.json: capture label
    m1: "Peg:M1"
    m2: "Peg:M2"
    m3: "Peg:M3"
    m4: "Peg:M4"
  hole:
    m1: "Block:M1"
    m2: "Block:M2"
    m3: "Block:M3"
    m4: "Block:M4"
