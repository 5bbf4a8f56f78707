# The paper's Section 4 scenario under realistic impairments (issue 21 item 3; docs/choices.md,
# "Pose noise, loss and delay together"): pose noise at an acoustic-positioning level, 10 %
# loss and 50 ms delay on the wrench link, the hover6 thrusters of config/thrusters.yaml.
# Values that differ from config/thrusters.yaml are marked [realistic]. Judged against its
# fair baseline: the same file with trigger.mode: time and the paper's law
# (controller.hold: 0, hold_terms: both, coupling_rate: 0, drift_filter: 0, trigger.filter: 0,
# integral_reference: filtered), on the same draws (thrusters.room applies to both), and
# against time-triggered control sending this file's own law, drift filter and low-pass
# (trigger.mode: time, integral_reference: filtered), a stronger baseline: 200-run Monte
# Carlo, 91.3 % fewer messages at the median (90.6 % the least, resends counted), x0.23 of
# the first's true error and x1.12 of the second's at the median (x1.19 at worst), no run
# crosses.
# docs/choices.md and docs/results.md have the studies.
name: realistic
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
  gamma: 0.2          # [realistic] m/s^3: noise-aware (the baseline's too): with 2 cm of pose
                      # noise the sliding condition |w| <= h^3 gamma never holds and gamma sgn
                      # makes d_hat a random walk of steps h gamma (docs/choices.md)
  switch: implicit_zoh  # [beyond the paper] implicit step with the set-valued sgn, its prediction
                        # exact for the input the plant holds over the step (no h/2 lag of
                        # v_hat, no chatter at small dt; no width to tune)
controller:
  alpha: 0.8          # (paper)
  beta: 1.2           # (paper)
  b1: 1.0             # (paper) b1 = c1 = 1
  c1: 1.0
  b2: 1.0             # (paper)
  c2: 2.0             # (paper)
  vd_dot: analytic    # [choice] derivative of the virtual law
  on_violation: stop  # a barrier crossing ends the run with a message
  hold: 0.3           # [realistic] s: the sig^alpha terms of (19), (23) evaluated for an
                      # input held 0.3 s (gain near zero capped at 1/T): under 2 cm of noise
                      # the paper's law (hold 0) saturates a thruster on 70 % of the steps
                      # and sends more; 40-run screen in docs/choices.md
  hold_terms: alpha   # [beyond the paper] hold only the term whose gain is unbounded at zero
  coupling_rate: 1.0  # [beyond the paper] 1/s: rho = 1 here (kappa2/kappa1 = 1 1/s): the
                      # paper's cross term
  drift_filter: 2.0   # [realistic] s: law (23) sees the observer's drift (d_hat and the
                      # innovation terms of Eq. (11)) through a 2 s low-pass: the innovation
                      # carries most of the pose noise, the disturbance it feeds forward is slow
                      # (40-run screen in docs/choices.md)
  link_delay_steps: 5 # [realistic] the observer integrates what the plant holds 50 ms later
trigger:
  mode: integral      # [beyond the paper] fire when the velocity the held wrench has added since the
                      # last event reaches tol_v (the correction law (19) makes at e1 = tolerance)
  tolerance: 0.009    # [realistic] m, rad: with the drift filtered the law's noise is small
                      # enough for a tolerance below the noise; the loop's limit cycle, whose
                      # amplitude goes with the tolerance, sets the error; with the resend
                      # (transport.resend) 0.009 keeps >= 90 % in every run (40-run screen:
                      # 0.008 90.0 % at the least, 0.0085 90.5 %, 0.009 90.8 %; docs/choices.md)
  cap: 20.0           # [beyond the paper] also fire when |m_j| reaches 20 tol_u,j: bounds the
                      # mismatch for the barrier argument (on |u_a - y|, y the low-pass)
  filter: 0.1         # [realistic] s: the low-pass tau_f of u_bar the rule sends (its lag
                      # feeds the limit cycle: 0.2 s with the drift filter errs more)
  integral_reference: raw  # [realistic] decide on the integral of u_a - u_bar (the raw law),
                      # send the low-pass: the noise averages out in the integral
transport:
  mode: wrench        # [choice] one WrenchStamped per event with all five channels
  drop_probability: 0.1  # [realistic] 10 % of the wrench messages lost
  delay_steps: 5      # [realistic] 50 ms delivery delay
  seed: 1             # [realistic] seed of the loss
  resend: true        # [beyond the paper] a lost wrench is followed by a fresh event 60 ms
                      # later, when the plant's next pose would carry its missing receipt
                      # (counted as a message): time-triggered control loses nothing by a lost
                      # message, the next one comes a step later; an event-triggered one holds
                      # the stale wrench until its next event (docs/choices.md)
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
thrusters:
  enabled: true       # [thrusters] the plant applies what the thrusters give
  layout: hover6      # [thrusters] stern pair (surge+yaw), vertical pair (heave+pitch),
                      # lateral pair (sway+yaw), 250 N each (docs/choices.md)
  law: governor       # [thrusters] the paper's law on a governed reference (docs/choices.md)
  budget: 0.5         # [thrusters] the governor's share of the guaranteed wrench box
  room: 0.25          # [realistic] the share of kappa1 the governor must leave to the law's
                      # own error: under 2 cm of noise that error reaches ~0.2 m in the
                      # transient (every Monte Carlo run with a room below 0.19 m stopped at
                      # the default 5 %, none above 0.21 m; docs/choices.md)
sensors:
  # [realistic] 2 cm per position axis: Kongsberg HiPAP 101 product description (document
  # 317748/F, "SSBL accuracy"): angular accuracy 0.14 deg and range accuracy 0.02 m (1 sigma,
  # Cymbal protocol), 2.4 cm across and 2 cm along the line of sight at a 10 m slant range;
  # 0.1 deg on pitch and yaw is an AHRS/INS assumption, not a cited figure
  pose_noise_std: [0.02, 0.02, 0.02, 0.0017453292519943296, 0.0017453292519943296]  # m, rad
  seed: 1
