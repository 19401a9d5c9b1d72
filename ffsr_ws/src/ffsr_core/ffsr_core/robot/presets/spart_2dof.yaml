# SPART's public 2-DOF planar example (NPS-SRL/SPART, examples/Workspace/DOF2_Data.m):
# a 0.5 m square base of 100 kg with two 0.5 m, 10 kg links. Used for cross-checks.
name: spart_2dof
base:
  mass: 100.0
  inertia: 4.166666666666667        # m0 * 0.5^2 / 6, kg m^2
  joint_offset: [0.25, 0.0]         # joint 1 on the base's right face, m
  size: [0.5, 0.5]
links:
  - {length: 0.5, mass: 10.0, inertia: 0.21041666666666667, com: 0.25, width: 0.05}
  - {length: 0.5, mass: 10.0, inertia: 0.21041666666666667, com: 0.25, width: 0.05}
payload_mass: 0.0
joint_limits: [[-3.141592653589793, 3.141592653589793], [-3.141592653589793, 3.141592653589793]]
periodic: [true, true]
