# The suite's 3-link robot: ffsr_default's base with its 3 m reach split over three 1 m
# links, so that the suite's maps, planners and nodes run on a 3-D joint space. A
# documented choice, not a robot of the source paper (which claims its method serves
# "space robots with any joint" but shows two):
# - the base is ffsr_default's (1000 kg, 1000 kg m^2 for the appendages out of the arm's
#   plane, 1 m bus with the arm on its top face), so the two robots' couplings compare;
# - three 1.0 m links of 13.33 kg: the same 3 m reach and 40 kg arm (4 % of the system's
#   mass) as ffsr_default, spread over one more joint, so ffsr_default's scenes fit its
#   workspace; the arm adds about as much rotational inertia as ffsr_default's;
# - joint 1 in [0, pi] (the arm works above the base), joints 2 and 3 full turns
#   (periodic): at the suite's 0.05 rad 3-D grid that is 63 x 126 x 126 = 1.0 M cells;
# - links 0.08 m wide (ffsr_default's are 0.1 m): three links folded back on each other
#   still leave a free band between them.
name: ffsr_3link
base:
  mass: 1000.0
  inertia: 1000.0                   # kg m^2, m0 (1 m)^2: appendages out of the arm's plane
  joint_offset: [0.0, 0.5]          # centre of the top face, base frame, m
  size: [1.0, 1.0]
links:
  # inertia = m (l^2 + w^2) / 12, a uniform bar
  - {length: 1.0, mass: 13.333333333333334, inertia: 1.1182222222222222, com: 0.5, width: 0.08}
  - {length: 1.0, mass: 13.333333333333334, inertia: 1.1182222222222222, com: 0.5, width: 0.08}
  - {length: 1.0, mass: 13.333333333333334, inertia: 1.1182222222222222, com: 0.5, width: 0.08}
payload_mass: 0.0
joint_limits: [[0.0, 3.141592653589793], [0.0, 6.283185307179586], [0.0, 6.283185307179586]]
periodic: [false, true, true]
