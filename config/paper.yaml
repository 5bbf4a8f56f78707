# Chen, Wang & Wang (2025), Section 4: two followers behind a virtual leader.
# Values the paper gives are marked (paper); values it leaves open are marked [choice]
# and explained in docs/equations.md §7 and docs/choices.md.
name: paper
simulation:
  dt: 0.01            # s   [choice] Table 1's TTM count 30,000 = T/dt
  duration: 300.0     # s   [choice]
  plant_substeps: 1   # RK4 sub-steps per dt, wrench held over the step
disturbance:
  kind: paper         # (paper) Section 4 psi_d(t)
  scale: 1.0
leader:
  kind: helix         # [choice] x0 = [20 sin(0.02t), 20(1-cos(0.02t)), 0.05t, 0, 0.02t]
  radius: 20.0        # m
  omega: 0.02         # rad/s
  climb_rate: 0.05    # m/s
observer:
  kind: rsdaso        # (paper) Eq. (11)
  a_bar: 0.8          # (paper) a = (0.8, 0.6, 0.4)
  b_bar: 1.2          # (paper) b = (1.2, 1.4, 1.6)
  mu: [11, 26, 16]    # (paper)
  eps: [11, 26, 16]   # (paper, printed "delta")
  gamma: 5.0          # (paper)
  switch: sgn         # (paper) sgn(x~); "tanh" is a smooth variant
controller:
  alpha: 0.8          # (paper)
  beta: 1.2           # (paper)
  b1: 1.0             # (paper) b1 = c1 = 1
  c1: 1.0
  b2: 1.0             # (paper)
  c2: 2.0             # (paper)
  vd_dot: analytic    # [choice] derivative of the virtual law
  on_violation: stop  # a barrier crossing ends the run with a message
trigger:
  mode: switching     # (paper) Eqs. (20)-(22)
  delta: 0.1          # (paper)
  ell: [0.01, 0.02, 0.05, 0.03, 0.10]   # (paper)
  chi: 0.1            # [choice] switching level
  s1: 0.01            # [choice]
  s2: 0.01            # [choice]
transport:
  mode: wrench        # [choice] one WrenchStamped per event with all five channels
followers:
  - name: auv1
    offset: [0.0, 3.0, 0.0, 0.0, 0.0]            # m, rad [choice]
    kappa1: 2.0                                   # (paper)
    kappa2: 2.0                                   # (paper)
    initial_error: [0.6, -0.5, 0.4, 0.1, 0.15]   # [choice]
  - name: auv2
    offset: [0.0, -3.0, 0.0, 0.0, 0.0]
    kappa1: 1.0
    kappa2: 1.0
    initial_error: [0.3, 0.3, -0.2, 0.05, -0.05]
