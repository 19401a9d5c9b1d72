# The suite's default robot. The source paper's Table 1 is unavailable, so this is a
# documented choice, not the paper's robot:
# - scale: two 1.5 m links (3 m reach) on a 1 m base, so 0.6 m obstacles are a real
#   obstruction and end-effector paths between a start and a goal are ~2.5-3.5 m long;
# - mass ratio: links 20 kg each on a 1000 kg base, the arm about 4 % of the system's
#   mass, as on real free-flyers, whose base (bus, tanks, appendages) dominates;
# - base inertia 1000 kg m^2 (radius of gyration 1 m), not the 167 kg m^2 of a uniform
#   1 m square of that mass: a satellite's inertia is dominated by its solar arrays and
#   other appendages, which lie out of the arm's plane of motion, so the collision
#   rectangle below stays the 1 m bus. The arm then adds 7-16 % to the system's
#   rotational inertia about the base CoM (folded to stretched);
# - resulting coupling: |J_bw| (rad of base attitude per rad of joint motion) lies in
#   about [0.028, 0.12] for joint 1 and [0, 0.037] for joint 2, so a start-to-goal motion
#   turns the base by ~0.05-0.15 rad: large enough for clear hot and cold zones in the
#   coupling map (highest with the arm stretched upwards, lowest folded), small enough
#   (under 10 degrees) for the obstruction map's fixed-attitude assumption to be a fair
#   approximation. (A 200 kg, 33 kg m^2 base, the first choice, turned the base by
#   0.7-0.9 rad per path, so the executed end effector missed the goal by ~1 m.)
# - joint 1 on the base's top face in [0, pi] (the arm works above the base), joint 2 a
#   full turn (periodic), as in the paper's configuration space.
name: ffsr_default
base:
  mass: 1000.0
  inertia: 1000.0                   # kg m^2, m0 (1 m)^2: appendages out of the arm's plane
  joint_offset: [0.0, 0.5]          # centre of the top face, base frame, m
  size: [1.0, 1.0]
links:
  # inertia = m (l^2 + w^2) / 12, a uniform bar
  - {length: 1.5, mass: 20.0, inertia: 3.7666666666666666, com: 0.75, width: 0.1}
  - {length: 1.5, mass: 20.0, inertia: 3.7666666666666666, com: 0.75, width: 0.1}
payload_mass: 0.0
joint_limits: [[0.0, 3.141592653589793], [0.0, 6.283185307179586]]
periodic: [false, true]
