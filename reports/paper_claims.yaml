# The paper's results (Section IV of the paper: Figs. 4-6 and the HIL claim), checked by
# `stewart-run` on every batch and shown side by side in report.md / report.html.
#
# Keys: a claim has `id`, `title`, `paper` (the paper's words), an optional `plot`
# (`signal`, `scenarios` overlaid in one plot, `difference: true` adds first − second), optional
# `targets` (a claim about the controller target: reported per target, a target other than the
# batch's is "not run", and a claim whose scenarios ran on none of them reads "not checked on a
# controller target"),
# and `checks`. Each check has a `criterion` (the text people read) and exactly one measurement:
#   monotonic:     {scenario, signal, direction: increasing|decreasing, tolerance (per sample), from_s}
#   change:        {scenario, signal, min, max}            final − initial value
#   difference:    {a, b, signal, max_abs}                  a − b at a's samples; max |Δ| and RMS Δ
#   terminal_rate: {scenario, signal, last_fraction, min, max}  least-squares slope over the tail
#   replay:        {scenario, max_abs_position_m, max_abs_angle_rad}  the run's recorded voltages
#                  applied open loop to a fresh plant, poses compared sample by sample
# Values are SI (m, rad, s). Scenario names are those in scenarios/. A check whose scenario is
# not in the batch is "not run"; a claim holds when all its checks hold.
claims:
  - id: fig4
    title: "Fig. 4: continuous-time model, constant positive voltage"
    paper: >
      "Fig. 4" shows the platform position increasing with a constant positive actuator
      voltage, which generates an upward displacement (initial pose X = [0, 0, 0.25, 0, 0, 0]).
    plot: {signal: pose.z, scenarios: [fig4_constant_voltage]}
    checks:
      - criterion: "z increases monotonically from z = 0.25 m under +1 V"
        monotonic: {scenario: fig4_constant_voltage, signal: pose.z, direction: increasing, from_s: 0.01}
      - criterion: "the upward displacement over 2 s exceeds 5 mm"
        change: {scenario: fig4_constant_voltage, signal: pose.z, min: 0.005}
      - criterion: "terminal rising speed within ±3 % of the closed form (1 V − V_hold)/(K_b·2πn/p)/J_z ≈ 5.39 mm/s"
        terminal_rate: {scenario: fig4_constant_voltage, signal: pose.z, last_fraction: 0.5, min: 0.00523, max: 0.00555}

  - id: fig5_fig6
    title: "Figs. 5 and 6: zero voltage, continuous time (rk4) vs discrete time (euler)"
    paper: >
      A constant zero voltage, where the generated actuator force is insufficient to support the
      platform weight, was then applied to validate both the continuous-time and discrete-time
      model. "Fig. 5" shows the position of the platform descending under gravitational forces
      while "Fig. 6" exhibits the same response for discrete-time.
    plot: {signal: pose.z, scenarios: [fig5_zero_voltage_continuous, fig6_zero_voltage_discrete], difference: true}
    checks:
      - criterion: "continuous time (Fig. 5): z decreases monotonically"
        monotonic: {scenario: fig5_zero_voltage_continuous, signal: pose.z, direction: decreasing, from_s: 0.005}
      - criterion: "discrete time (Fig. 6): z decreases monotonically"
        monotonic: {scenario: fig6_zero_voltage_discrete, signal: pose.z, direction: decreasing, from_s: 0.005}
      - criterion: "the same response: |Δz| < 1 mm over 2 s"
        difference: {a: fig5_zero_voltage_continuous, b: fig6_zero_voltage_discrete, signal: pose.z, max_abs: 0.001}
      - criterion: "continuous time: terminal sinking speed within ±5 % of −V_hold/(K_b·2πn/p)/J_z ≈ −0.758 mm/s"
        terminal_rate: {scenario: fig5_zero_voltage_continuous, signal: pose.z, last_fraction: 0.5, min: -0.000796, max: -0.000720}
      - criterion: "discrete time: terminal sinking speed within ±5 % of ≈ −0.758 mm/s"
        terminal_rate: {scenario: fig6_zero_voltage_discrete, signal: pose.z, last_fraction: 0.5, min: -0.000796, max: -0.000720}

  - id: hil
    title: "HIL: the response with the controller on the target equals the response to the same voltages applied directly"
    paper: >
      The HIL architecture was successfully validated by generating the actuator voltage
      commands on the embedded development board and transmitting them to the digital twin in
      real time. The platform response was consistent with the behavior obtained using
      equivalent constant voltage inputs applied directly in MATLAB.
    # On `sim` the replay differs by 0 by construction: only qemu or serial check the claim.
    targets: [qemu, serial]
    checks:
      - criterion: "closed-loop PID heave step vs open-loop replay of the voltages it sent: max |Δ position| < 1 µm and max |Δ angle| < 1 µrad"
        replay: {scenario: pid_step_heave, max_abs_position_m: 1.0e-6, max_abs_angle_rad: 1.0e-6}
