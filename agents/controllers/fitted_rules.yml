# Constants of the fitted_rule baseline, keyed by env id; written by
# `python -m agents.controllers.fit_rule --all` (docs/agents.md).
format: slope_env.fitted_rules/1
rules:
  SlopeTraction-v0:
    form: hook_switch
    eccentricity: 0.16666666666666666
    hook_height_high: 35.0
    hook_height_low: 0.0
    switch_slope: [-0.06386597347918362, 1.8627062858643244, -6.940888246946948, 11.120697656809966, -7.275023970110501]
    fit:
      seeds: [0, 8191]
      samples_per_round: 81920
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
  SlopeTractionRandomSoil-v0:
    form: hook_switch
    eccentricity: 0.16666666666666666
    hook_height_high: 35.0
    hook_height_low: 0.0
    switch_slope: [-0.058232703338122804, 1.784037010045776, -6.018353975155475, 7.915988302523078, -3.7195289966005625]
    fit:
      seeds: [0, 8191]
      samples_per_round: 81920
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
  SlopeTractionStable-v0:
    form: front_load_line
    hook_height: 15.0
    eccentricity_offset: [0.3071808624449214, -0.5685861161440267, 2.1698319811300295, -3.4861844258293573,
      2.302421301596415]
    eccentricity_slope: [-0.1174095419569077, -0.02246678600880892]
    fit:
      seeds: [0, 12287]
      max_share_below_f_W: 0.002
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 7.669, share_below_f_W: 0.0, settled_steps: 23903}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 5.871, share_below_f_W: 0.0, settled_steps: 24126}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 4.519, share_below_f_W: 0.0, settled_steps: 24286}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 8.641, share_below_f_W: 0.0, settled_steps: 23893}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 6.944, share_below_f_W: 0.0, settled_steps: 24090}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 5.847, share_below_f_W: 0.0, settled_steps: 24214}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 9.631, share_below_f_W: 0.0, settled_steps: 23861}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 8.143, share_below_f_W: 0.0, settled_steps: 24049}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 7.248, share_below_f_W: 0.0, settled_steps: 24146}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 10.599, share_below_f_W: 0.0, settled_steps: 23791}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 9.352, share_below_f_W: 0.0, settled_steps: 23920}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 8.581, share_below_f_W: 0.0, settled_steps: 24026}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 11.547, share_below_f_W: 0.000211, settled_steps: 23678}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 10.532, share_below_f_W: 0.00021, settled_steps: 23828}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 9.846, share_below_f_W: 0.000167, settled_steps: 23918}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 12.447, share_below_f_W: 0.000975, settled_steps: 23586}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 11.717, share_below_f_W: 0.000929, settled_steps: 23673}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 11.106, share_below_f_W: 0.000926, settled_steps: 23747}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 13.374, share_below_f_W: 0.001661, settled_steps: 23474}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 12.765, share_below_f_W: 0.001444, settled_steps: 23544}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 12.367, share_below_f_W: 0.001441, settled_steps: 23591}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 14.161, share_below_f_W: 0.002521, settled_steps: 23399}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 13.521, share_below_f_W: 0.002429, settled_steps: 23470}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 13.151, share_below_f_W: 0.002382, settled_steps: 23509}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 14.539, share_below_f_W: 0.003259, settled_steps: 23320}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 13.985, share_below_f_W: 0.003165, settled_steps: 23383}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 13.783, share_below_f_W: 0.003118, settled_steps: 23411}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 14.502, share_below_f_W: 0.005013, settled_steps: 23340}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 14.026, share_below_f_W: 0.003804, settled_steps: 23395}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 13.895, share_below_f_W: 0.003717, settled_steps: 23407}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 14.005, share_below_f_W: 0.006116, settled_steps: 23380}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 13.474, share_below_f_W: 0.005416, settled_steps: 23451}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 13.148, share_below_f_W: 0.004854, settled_steps: 23487}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 6.916, share_below_f_W: 0.004181, settled_steps: 24158}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 5.202, share_below_f_W: 0.003905, settled_steps: 24325}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 2.473, share_below_f_W: 0.00345, settled_steps: 24640}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: -1.587, share_below_f_W: 0.003722, settled_steps: 24989}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: -3.639, share_below_f_W: 0.003528, settled_steps: 25226}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: -6.869, share_below_f_W: 0.00329, settled_steps: 25534}
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
  SlopeTractionStable-v1:
    form: front_load_line
    hook_height: 15.0
    eccentricity_offset: [0.3071808624449214, -0.5685861161440267, 2.1698319811300295, -3.4861844258293573,
      2.302421301596415]
    eccentricity_slope: [-0.1174095419569077, -0.02246678600880892]
    fit:
      seeds: [0, 12287]
      max_share_below_f_W: 0.002
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 7.669, share_below_f_W: 0.0, settled_steps: 23903}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 5.871, share_below_f_W: 0.0, settled_steps: 24126}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 4.519, share_below_f_W: 0.0, settled_steps: 24286}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 8.641, share_below_f_W: 0.0, settled_steps: 23893}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 6.944, share_below_f_W: 0.0, settled_steps: 24090}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 5.847, share_below_f_W: 0.0, settled_steps: 24214}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 9.631, share_below_f_W: 0.0, settled_steps: 23861}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 8.143, share_below_f_W: 0.0, settled_steps: 24049}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 7.248, share_below_f_W: 0.0, settled_steps: 24146}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 10.599, share_below_f_W: 0.0, settled_steps: 23791}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 9.352, share_below_f_W: 0.0, settled_steps: 23920}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 8.581, share_below_f_W: 0.0, settled_steps: 24026}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 11.547, share_below_f_W: 0.000211, settled_steps: 23678}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 10.532, share_below_f_W: 0.00021, settled_steps: 23828}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 9.846, share_below_f_W: 0.000167, settled_steps: 23918}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 12.447, share_below_f_W: 0.000975, settled_steps: 23586}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 11.717, share_below_f_W: 0.000929, settled_steps: 23673}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 11.106, share_below_f_W: 0.000926, settled_steps: 23747}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 13.374, share_below_f_W: 0.001661, settled_steps: 23474}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 12.765, share_below_f_W: 0.001444, settled_steps: 23544}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 12.367, share_below_f_W: 0.001441, settled_steps: 23591}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 14.161, share_below_f_W: 0.002521, settled_steps: 23399}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 13.521, share_below_f_W: 0.002429, settled_steps: 23470}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 13.151, share_below_f_W: 0.002382, settled_steps: 23509}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 14.539, share_below_f_W: 0.003259, settled_steps: 23320}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 13.985, share_below_f_W: 0.003165, settled_steps: 23383}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 13.783, share_below_f_W: 0.003118, settled_steps: 23411}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 14.502, share_below_f_W: 0.005013, settled_steps: 23340}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 14.026, share_below_f_W: 0.003804, settled_steps: 23395}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 13.895, share_below_f_W: 0.003717, settled_steps: 23407}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 14.005, share_below_f_W: 0.006116, settled_steps: 23380}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 13.474, share_below_f_W: 0.005416, settled_steps: 23451}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 13.148, share_below_f_W: 0.004854, settled_steps: 23487}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 6.916, share_below_f_W: 0.004181, settled_steps: 24158}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 5.202, share_below_f_W: 0.003905, settled_steps: 24325}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 2.473, share_below_f_W: 0.00345, settled_steps: 24640}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: -1.587, share_below_f_W: 0.003722, settled_steps: 24989}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: -3.639, share_below_f_W: 0.003528, settled_steps: 25226}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: -6.869, share_below_f_W: 0.00329, settled_steps: 25534}
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
  SlopeTractionWide-v0:
    form: hook_switch
    eccentricity: 0.16666666666666666
    hook_height_high: 35.0
    hook_height_low: 0.0
    switch_slope: [-0.06386597416019348, 1.8627063050218111, -6.940888381939941, 11.120698023138221, -7.275024313586945]
    fit:
      seeds: [0, 8191]
      samples_per_round: 81920
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
  SlopeTractionWide-v1:
    form: hook_switch
    eccentricity: 0.16666666666666666
    hook_height_high: 35.0
    hook_height_low: 0.0
    switch_slope: [-0.06386597416019348, 1.8627063050218111, -6.940888381939941, 11.120698023138221, -7.275024313586945]
    fit:
      seeds: [0, 8191]
      samples_per_round: 81920
      episodes_per_round: 4096
      env_kwargs:
        initial_mechanism: random
        max_episode_steps: 20
        slip_mode: log_steps
        slip_range: [0.035, 0.55]
