# The suite's default robot. The source paper's Table 1 is unavailable, so this is a
# documented choice, not the paper's robot:
# - scale: two 1.5 m links (3 m reach) on a 1 m base, so 0.6 m obstacles are a real
#   obstruction and end-effector paths between the start and goal are ~3-4 m long;
# - mass ratio: links 20 kg each on a 200 kg base (arm about 1/6 of the system), a ratio
#   typical of free-flyer studies: strong enough coupling for clear hot and cold zones,
#   light enough that the base keeps its rough place;
# - joint 1 on the base's top face in [0, pi] (the arm works above the base), joint 2 a
#   full turn (periodic), as in the paper's configuration space.
name: ffsr_default
base:
  mass: 200.0
  inertia: 33.333333333333336       # m0 (1^2 + 1^2) / 12, a uniform 1 m square, kg m^2
  joint_offset: [0.0, 0.5]          # centre of the top face, base frame, m
  size: [1.0, 1.0]
links:
  # inertia = m (l^2 + w^2) / 12, a uniform bar
  - {length: 1.5, mass: 20.0, inertia: 3.7666666666666666, com: 0.75, width: 0.1}
  - {length: 1.5, mass: 20.0, inertia: 3.7666666666666666, com: 0.75, width: 0.1}
payload_mass: 0.0
joint_limits: [[0.0, 3.141592653589793], [0.0, 6.283185307179586]]
periodic: [false, true]
