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
  SlopeTractionAnticipation-v0:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.31368496092926834, -0.8735672681431645, 3.541091681546791, -6.428570801801298,
      5.009570020376933]
    eccentricity_slope: [0.03686793847623171, -0.03376765578346807]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.061, share_below_f_W: 0.002788, settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.364, share_below_f_W: 0.00269, settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.034, share_below_f_W: 0.002525, settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.711, share_below_f_W: 0.00157, settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.074, share_below_f_W: 0.001486, settled_steps: 12790}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.656, share_below_f_W: 0.00148, settled_steps: 12840}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.372, share_below_f_W: 0.001943, settled_steps: 12865}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.788, share_below_f_W: 0.001549, settled_steps: 12913}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.41, share_below_f_W: 0.00139, settled_steps: 12951}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.033, share_below_f_W: 0.012138, settled_steps: 13017}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.53, share_below_f_W: 0.008963, settled_steps: 13054}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.156, share_below_f_W: 0.007569, settled_steps: 13080}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.698, share_below_f_W: 0.025518, settled_steps: 13128}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.303, share_below_f_W: 0.023604, settled_steps: 13176}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 199.948, share_below_f_W: 0.020991, settled_steps: 13196}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.363, share_below_f_W: 0.041175, settled_steps: 13212}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.085, share_below_f_W: 0.0384, settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.724, share_below_f_W: 0.035884, settled_steps: 13237}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.095, share_below_f_W: 0.061894, settled_steps: 13297}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.842, share_below_f_W: 0.058633, settled_steps: 13286}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.538, share_below_f_W: 0.055163, settled_steps: 13306}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.784, share_below_f_W: 0.090465, settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.595, share_below_f_W: 0.087815, settled_steps: 13517}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.433, share_below_f_W: 0.08479, settled_steps: 13504}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.431, share_below_f_W: 0.131567, settled_steps: 13666}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.235, share_below_f_W: 0.12511, settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.12, share_below_f_W: 0.122415, settled_steps: 13683}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.484, share_below_f_W: 0.159525, settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.358, share_below_f_W: 0.154267, settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.274, share_below_f_W: 0.152315, settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.985, share_below_f_W: 0.173234, settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.806, share_below_f_W: 0.165471, settled_steps: 14214}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.638, share_below_f_W: 0.160034, settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.194, share_below_f_W: 0.178483, settled_steps: 14556}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.943, share_below_f_W: 0.169801, settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.76, share_below_f_W: 0.165032, settled_steps: 14579}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.28, share_below_f_W: 0.181524, settled_steps: 14808}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.821, share_below_f_W: 0.167319, settled_steps: 14816}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.501, share_below_f_W: 0.140164, settled_steps: 14854}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipation-v1:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3136812533888951, -0.873532490868709, 3.5410789319702882, -6.428806486309969,
      5.009890156253346]
    eccentricity_slope: [0.03684835305607695, -0.033815109113107686]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.056, mean_reward: 0.004964, share_below_f_W: 0.002788,
        settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.362, mean_reward: 0.004936, share_below_f_W: 0.00269,
        settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.033, mean_reward: 0.004923, share_below_f_W: 0.002525,
        settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.706, mean_reward: 0.005001, share_below_f_W: 0.00157,
        settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.087, mean_reward: 0.004975, share_below_f_W: 0.001486,
        settled_steps: 12788}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.746, mean_reward: 0.004961, share_below_f_W: 0.00148,
        settled_steps: 12834}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.369, mean_reward: 0.005036, share_below_f_W: 0.001944,
        settled_steps: 12862}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.834, mean_reward: 0.005013, share_below_f_W: 0.001627,
        settled_steps: 12904}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.521, mean_reward: 0.005, share_below_f_W: 0.001545,
        settled_steps: 12944}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.079, mean_reward: 0.00506, share_below_f_W: 0.012217,
        settled_steps: 13015}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.63, mean_reward: 0.005044, share_below_f_W: 0.00958,
        settled_steps: 13048}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.312, mean_reward: 0.005032, share_below_f_W: 0.00796,
        settled_steps: 13065}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.76, mean_reward: 0.005053, share_below_f_W: 0.025977,
        settled_steps: 13127}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.385, mean_reward: 0.005044, share_below_f_W: 0.024138,
        settled_steps: 13174}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 200.071, mean_reward: 0.005036, share_below_f_W: 0.021906,
        settled_steps: 13193}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.456, mean_reward: 0.005021, share_below_f_W: 0.041954,
        settled_steps: 13205}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.121, mean_reward: 0.005017, share_below_f_W: 0.038778,
        settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.856, mean_reward: 0.005013, share_below_f_W: 0.03641,
        settled_steps: 13238}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.14, mean_reward: 0.004961, share_below_f_W: 0.062392,
        settled_steps: 13287}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.907, mean_reward: 0.004962, share_below_f_W: 0.059862,
        settled_steps: 13314}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.647, mean_reward: 0.004963, share_below_f_W: 0.056324,
        settled_steps: 13298}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.81, mean_reward: 0.004866, share_below_f_W: 0.091124,
        settled_steps: 13509}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.645, mean_reward: 0.00487, share_below_f_W: 0.088614,
        settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.532, mean_reward: 0.004873, share_below_f_W: 0.086934,
        settled_steps: 13516}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.452, mean_reward: 0.004709, share_below_f_W: 0.132465,
        settled_steps: 13664}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.255, mean_reward: 0.004722, share_below_f_W: 0.12606,
        settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.136, mean_reward: 0.004729, share_below_f_W: 0.122753,
        settled_steps: 13686}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.479, mean_reward: 0.004528, share_below_f_W: 0.159597,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.362, mean_reward: 0.004539, share_below_f_W: 0.154339,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.281, mean_reward: 0.004546, share_below_f_W: 0.15253,
        settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.982, mean_reward: 0.004354, share_below_f_W: 0.172882,
        settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.799, mean_reward: 0.004372, share_below_f_W: 0.165013,
        settled_steps: 14211}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.648, mean_reward: 0.004387, share_below_f_W: 0.160034,
        settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.181, mean_reward: 0.004161, share_below_f_W: 0.178022,
        settled_steps: 14560}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.978, mean_reward: 0.004183, share_below_f_W: 0.170487,
        settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.754, mean_reward: 0.004205, share_below_f_W: 0.164232,
        settled_steps: 14583}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.27, mean_reward: 0.003921, share_below_f_W: 0.180228,
        settled_steps: 14809}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.783, mean_reward: 0.003973, share_below_f_W: 0.166127,
        settled_steps: 14826}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.606, mean_reward: 0.004077, share_below_f_W: 0.141664,
        settled_steps: 14852}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipation-v2:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3136812533756869, -0.8735324908062043, 3.541078931413468, -6.428806484286499,
      5.00989015373128]
    eccentricity_slope: [0.03684835306310555, -0.033815109126851345]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.056, mean_reward: 0.004964, share_below_f_W: 0.002788,
        settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.362, mean_reward: 0.004936, share_below_f_W: 0.00269,
        settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.033, mean_reward: 0.004923, share_below_f_W: 0.002525,
        settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.706, mean_reward: 0.005001, share_below_f_W: 0.00157,
        settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.087, mean_reward: 0.004975, share_below_f_W: 0.001486,
        settled_steps: 12788}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.746, mean_reward: 0.004961, share_below_f_W: 0.00148,
        settled_steps: 12834}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.369, mean_reward: 0.005036, share_below_f_W: 0.001944,
        settled_steps: 12862}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.834, mean_reward: 0.005013, share_below_f_W: 0.001627,
        settled_steps: 12904}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.521, mean_reward: 0.005, share_below_f_W: 0.001545,
        settled_steps: 12944}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.079, mean_reward: 0.00506, share_below_f_W: 0.012217,
        settled_steps: 13015}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.63, mean_reward: 0.005044, share_below_f_W: 0.00958,
        settled_steps: 13048}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.312, mean_reward: 0.005032, share_below_f_W: 0.00796,
        settled_steps: 13065}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.76, mean_reward: 0.005053, share_below_f_W: 0.025977,
        settled_steps: 13127}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.385, mean_reward: 0.005044, share_below_f_W: 0.024138,
        settled_steps: 13174}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 200.071, mean_reward: 0.005036, share_below_f_W: 0.021906,
        settled_steps: 13193}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.456, mean_reward: 0.005021, share_below_f_W: 0.041954,
        settled_steps: 13205}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.121, mean_reward: 0.005017, share_below_f_W: 0.038778,
        settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.856, mean_reward: 0.005013, share_below_f_W: 0.03641,
        settled_steps: 13238}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.14, mean_reward: 0.004961, share_below_f_W: 0.062392,
        settled_steps: 13287}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.907, mean_reward: 0.004962, share_below_f_W: 0.059862,
        settled_steps: 13314}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.647, mean_reward: 0.004963, share_below_f_W: 0.056324,
        settled_steps: 13298}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.81, mean_reward: 0.004866, share_below_f_W: 0.091124,
        settled_steps: 13509}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.645, mean_reward: 0.00487, share_below_f_W: 0.088614,
        settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.532, mean_reward: 0.004873, share_below_f_W: 0.086934,
        settled_steps: 13516}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.452, mean_reward: 0.004709, share_below_f_W: 0.132465,
        settled_steps: 13664}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.255, mean_reward: 0.004722, share_below_f_W: 0.12606,
        settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.136, mean_reward: 0.004729, share_below_f_W: 0.122753,
        settled_steps: 13686}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.479, mean_reward: 0.004528, share_below_f_W: 0.159597,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.362, mean_reward: 0.004539, share_below_f_W: 0.154339,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.281, mean_reward: 0.004546, share_below_f_W: 0.15253,
        settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.982, mean_reward: 0.004354, share_below_f_W: 0.172882,
        settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.799, mean_reward: 0.004372, share_below_f_W: 0.165013,
        settled_steps: 14211}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.648, mean_reward: 0.004387, share_below_f_W: 0.160034,
        settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.181, mean_reward: 0.004161, share_below_f_W: 0.178022,
        settled_steps: 14560}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.978, mean_reward: 0.004183, share_below_f_W: 0.170487,
        settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.754, mean_reward: 0.004205, share_below_f_W: 0.164232,
        settled_steps: 14583}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.27, mean_reward: 0.003921, share_below_f_W: 0.180228,
        settled_steps: 14809}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.783, mean_reward: 0.003973, share_below_f_W: 0.166127,
        settled_steps: 14826}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.606, mean_reward: 0.004077, share_below_f_W: 0.141664,
        settled_steps: 14852}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipation-v3:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3140853622290011, -0.8822425245760069, 3.5978481777455817, -6.5721139724731295,
      5.1295533427833995]
    eccentricity_slope: [0.03648726967690305, -0.034363157626742455]
    fit:
      seeds: [0, 12287]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 155.254, mean_reward: -0.002313, share_below_f_W: 0.093545,
        settled_steps: 195617}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 154.652, mean_reward: -0.002295, share_below_f_W: 0.089729,
        settled_steps: 196637}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 154.081, mean_reward: -0.00228, share_below_f_W: 0.086451,
        settled_steps: 197603}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 155.892, mean_reward: -0.00203, share_below_f_W: 0.078017,
        settled_steps: 197072}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 155.339, mean_reward: -0.00202, share_below_f_W: 0.074097,
        settled_steps: 197917}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 154.814, mean_reward: -0.002012, share_below_f_W: 0.072101,
        settled_steps: 198875}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 156.555, mean_reward: -0.001774, share_below_f_W: 0.061038,
        settled_steps: 198696}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 156.058, mean_reward: -0.001771, share_below_f_W: 0.058206,
        settled_steps: 199654}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 155.602, mean_reward: -0.00177, share_below_f_W: 0.055381,
        settled_steps: 200413}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 157.245, mean_reward: -0.001552, share_below_f_W: 0.041886,
        settled_steps: 200831}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 156.789, mean_reward: -0.001557, share_below_f_W: 0.039234,
        settled_steps: 201560}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 156.431, mean_reward: -0.001561, share_below_f_W: 0.037132,
        settled_steps: 202145}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 157.922, mean_reward: -0.001401, share_below_f_W: 0.020423,
        settled_steps: 202662}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 157.535, mean_reward: -0.001412, share_below_f_W: 0.018867,
        settled_steps: 203209}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 157.215, mean_reward: -0.001421, share_below_f_W: 0.017805,
        settled_steps: 203763}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 158.608, mean_reward: -0.00133, share_below_f_W: 0.004061,
        settled_steps: 204638}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 158.302, mean_reward: -0.001342, share_below_f_W: 0.003598,
        settled_steps: 205101}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 158.017, mean_reward: -0.001353, share_below_f_W: 0.003212,
        settled_steps: 205504}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 159.292, mean_reward: -0.001311, share_below_f_W: 0.0,
        settled_steps: 206579}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 159.054, mean_reward: -0.001321, share_below_f_W: 0.0,
        settled_steps: 206917}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 158.83, mean_reward: -0.001331, share_below_f_W: 0.0,
        settled_steps: 207244}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 159.965, mean_reward: -0.001294, share_below_f_W: 0.0,
        settled_steps: 208745}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 159.783, mean_reward: -0.001302, share_below_f_W: 0.0,
        settled_steps: 208993}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 159.614, mean_reward: -0.001309, share_below_f_W: 0.0,
        settled_steps: 209232}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 160.552, mean_reward: -0.001273, share_below_f_W: 8.5e-05,
        settled_steps: 210980}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 160.404, mean_reward: -0.00128, share_below_f_W: 1.4e-05,
        settled_steps: 211164}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 160.267, mean_reward: -0.001286, share_below_f_W: 0.0,
        settled_steps: 211364}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 160.565, mean_reward: -0.001273, share_below_f_W: 0.002373,
        settled_steps: 214054}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 160.438, mean_reward: -0.001279, share_below_f_W: 0.00098,
        settled_steps: 214230}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 160.31, mean_reward: -0.001285, share_below_f_W: 0.000303,
        settled_steps: 214437}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 160.095, mean_reward: -0.001291, share_below_f_W: 0.003329,
        settled_steps: 217752}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 159.928, mean_reward: -0.001298, share_below_f_W: 0.001119,
        settled_steps: 217998}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 159.763, mean_reward: -0.001306, share_below_f_W: 0.000335,
        settled_steps: 218231}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 159.415, mean_reward: -0.001317, share_below_f_W: 0.004172,
        settled_steps: 221690}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 159.186, mean_reward: -0.001327, share_below_f_W: 0.001833,
        settled_steps: 222046}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 158.968, mean_reward: -0.001337, share_below_f_W: 0.000927,
        settled_steps: 222335}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 158.57, mean_reward: -0.00139, share_below_f_W: 0.016682,
        settled_steps: 225754}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 158.06, mean_reward: -0.001408, share_below_f_W: 0.012627,
        settled_steps: 226420}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 156.677, mean_reward: -0.001461, share_below_f_W: 0.007943,
        settled_steps: 228254}
      episodes_per_round: 4096
      env_kwargs: {}
  SlopeTractionAnticipationNoMap-v0:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.31368496092926834, -0.8735672681431645, 3.541091681546791, -6.428570801801298,
      5.009570020376933]
    eccentricity_slope: [0.03686793847623171, -0.03376765578346807]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.061, share_below_f_W: 0.002788, settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.364, share_below_f_W: 0.00269, settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.034, share_below_f_W: 0.002525, settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.711, share_below_f_W: 0.00157, settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.074, share_below_f_W: 0.001486, settled_steps: 12790}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.656, share_below_f_W: 0.00148, settled_steps: 12840}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.372, share_below_f_W: 0.001943, settled_steps: 12865}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.788, share_below_f_W: 0.001549, settled_steps: 12913}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.41, share_below_f_W: 0.00139, settled_steps: 12951}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.033, share_below_f_W: 0.012138, settled_steps: 13017}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.53, share_below_f_W: 0.008963, settled_steps: 13054}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.156, share_below_f_W: 0.007569, settled_steps: 13080}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.698, share_below_f_W: 0.025518, settled_steps: 13128}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.303, share_below_f_W: 0.023604, settled_steps: 13176}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 199.948, share_below_f_W: 0.020991, settled_steps: 13196}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.363, share_below_f_W: 0.041175, settled_steps: 13212}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.085, share_below_f_W: 0.0384, settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.724, share_below_f_W: 0.035884, settled_steps: 13237}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.095, share_below_f_W: 0.061894, settled_steps: 13297}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.842, share_below_f_W: 0.058633, settled_steps: 13286}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.538, share_below_f_W: 0.055163, settled_steps: 13306}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.784, share_below_f_W: 0.090465, settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.595, share_below_f_W: 0.087815, settled_steps: 13517}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.433, share_below_f_W: 0.08479, settled_steps: 13504}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.431, share_below_f_W: 0.131567, settled_steps: 13666}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.235, share_below_f_W: 0.12511, settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.12, share_below_f_W: 0.122415, settled_steps: 13683}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.484, share_below_f_W: 0.159525, settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.358, share_below_f_W: 0.154267, settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.274, share_below_f_W: 0.152315, settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.985, share_below_f_W: 0.173234, settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.806, share_below_f_W: 0.165471, settled_steps: 14214}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.638, share_below_f_W: 0.160034, settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.194, share_below_f_W: 0.178483, settled_steps: 14556}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.943, share_below_f_W: 0.169801, settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.76, share_below_f_W: 0.165032, settled_steps: 14579}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.28, share_below_f_W: 0.181524, settled_steps: 14808}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.821, share_below_f_W: 0.167319, settled_steps: 14816}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.501, share_below_f_W: 0.140164, settled_steps: 14854}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipationNoMap-v1:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3136812533888951, -0.873532490868709, 3.5410789319702882, -6.428806486309969,
      5.009890156253346]
    eccentricity_slope: [0.03684835305607695, -0.033815109113107686]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.056, mean_reward: 0.004964, share_below_f_W: 0.002788,
        settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.362, mean_reward: 0.004936, share_below_f_W: 0.00269,
        settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.033, mean_reward: 0.004923, share_below_f_W: 0.002525,
        settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.706, mean_reward: 0.005001, share_below_f_W: 0.00157,
        settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.087, mean_reward: 0.004975, share_below_f_W: 0.001486,
        settled_steps: 12788}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.746, mean_reward: 0.004961, share_below_f_W: 0.00148,
        settled_steps: 12834}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.369, mean_reward: 0.005036, share_below_f_W: 0.001944,
        settled_steps: 12862}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.834, mean_reward: 0.005013, share_below_f_W: 0.001627,
        settled_steps: 12904}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.521, mean_reward: 0.005, share_below_f_W: 0.001545,
        settled_steps: 12944}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.079, mean_reward: 0.00506, share_below_f_W: 0.012217,
        settled_steps: 13015}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.63, mean_reward: 0.005044, share_below_f_W: 0.00958,
        settled_steps: 13048}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.312, mean_reward: 0.005032, share_below_f_W: 0.00796,
        settled_steps: 13065}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.76, mean_reward: 0.005053, share_below_f_W: 0.025977,
        settled_steps: 13127}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.385, mean_reward: 0.005044, share_below_f_W: 0.024138,
        settled_steps: 13174}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 200.071, mean_reward: 0.005036, share_below_f_W: 0.021906,
        settled_steps: 13193}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.456, mean_reward: 0.005021, share_below_f_W: 0.041954,
        settled_steps: 13205}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.121, mean_reward: 0.005017, share_below_f_W: 0.038778,
        settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.856, mean_reward: 0.005013, share_below_f_W: 0.03641,
        settled_steps: 13238}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.14, mean_reward: 0.004961, share_below_f_W: 0.062392,
        settled_steps: 13287}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.907, mean_reward: 0.004962, share_below_f_W: 0.059862,
        settled_steps: 13314}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.647, mean_reward: 0.004963, share_below_f_W: 0.056324,
        settled_steps: 13298}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.81, mean_reward: 0.004866, share_below_f_W: 0.091124,
        settled_steps: 13509}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.645, mean_reward: 0.00487, share_below_f_W: 0.088614,
        settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.532, mean_reward: 0.004873, share_below_f_W: 0.086934,
        settled_steps: 13516}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.452, mean_reward: 0.004709, share_below_f_W: 0.132465,
        settled_steps: 13664}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.255, mean_reward: 0.004722, share_below_f_W: 0.12606,
        settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.136, mean_reward: 0.004729, share_below_f_W: 0.122753,
        settled_steps: 13686}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.479, mean_reward: 0.004528, share_below_f_W: 0.159597,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.362, mean_reward: 0.004539, share_below_f_W: 0.154339,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.281, mean_reward: 0.004546, share_below_f_W: 0.15253,
        settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.982, mean_reward: 0.004354, share_below_f_W: 0.172882,
        settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.799, mean_reward: 0.004372, share_below_f_W: 0.165013,
        settled_steps: 14211}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.648, mean_reward: 0.004387, share_below_f_W: 0.160034,
        settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.181, mean_reward: 0.004161, share_below_f_W: 0.178022,
        settled_steps: 14560}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.978, mean_reward: 0.004183, share_below_f_W: 0.170487,
        settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.754, mean_reward: 0.004205, share_below_f_W: 0.164232,
        settled_steps: 14583}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.27, mean_reward: 0.003921, share_below_f_W: 0.180228,
        settled_steps: 14809}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.783, mean_reward: 0.003973, share_below_f_W: 0.166127,
        settled_steps: 14826}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.606, mean_reward: 0.004077, share_below_f_W: 0.141664,
        settled_steps: 14852}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipationNoMap-v2:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3136812533756869, -0.8735324908062043, 3.541078931413468, -6.428806484286499,
      5.00989015373128]
    eccentricity_slope: [0.03684835306310555, -0.033815109126851345]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 198.056, mean_reward: 0.004964, share_below_f_W: 0.002788,
        settled_steps: 12555}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 197.362, mean_reward: 0.004936, share_below_f_W: 0.00269,
        settled_steps: 12638}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 197.033, mean_reward: 0.004923, share_below_f_W: 0.002525,
        settled_steps: 12672}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 198.706, mean_reward: 0.005001, share_below_f_W: 0.00157,
        settled_steps: 12735}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 198.087, mean_reward: 0.004975, share_below_f_W: 0.001486,
        settled_steps: 12788}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 197.746, mean_reward: 0.004961, share_below_f_W: 0.00148,
        settled_steps: 12834}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 199.369, mean_reward: 0.005036, share_below_f_W: 0.001944,
        settled_steps: 12862}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 198.834, mean_reward: 0.005013, share_below_f_W: 0.001627,
        settled_steps: 12904}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 198.521, mean_reward: 0.005, share_below_f_W: 0.001545,
        settled_steps: 12944}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 200.079, mean_reward: 0.00506, share_below_f_W: 0.012217,
        settled_steps: 13015}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 199.63, mean_reward: 0.005044, share_below_f_W: 0.00958,
        settled_steps: 13048}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 199.312, mean_reward: 0.005032, share_below_f_W: 0.00796,
        settled_steps: 13065}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.76, mean_reward: 0.005053, share_below_f_W: 0.025977,
        settled_steps: 13127}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 200.385, mean_reward: 0.005044, share_below_f_W: 0.024138,
        settled_steps: 13174}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 200.071, mean_reward: 0.005036, share_below_f_W: 0.021906,
        settled_steps: 13193}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 201.456, mean_reward: 0.005021, share_below_f_W: 0.041954,
        settled_steps: 13205}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 201.121, mean_reward: 0.005017, share_below_f_W: 0.038778,
        settled_steps: 13229}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 200.856, mean_reward: 0.005013, share_below_f_W: 0.03641,
        settled_steps: 13238}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 202.14, mean_reward: 0.004961, share_below_f_W: 0.062392,
        settled_steps: 13287}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.907, mean_reward: 0.004962, share_below_f_W: 0.059862,
        settled_steps: 13314}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.647, mean_reward: 0.004963, share_below_f_W: 0.056324,
        settled_steps: 13298}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.81, mean_reward: 0.004866, share_below_f_W: 0.091124,
        settled_steps: 13509}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.645, mean_reward: 0.00487, share_below_f_W: 0.088614,
        settled_steps: 13508}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.532, mean_reward: 0.004873, share_below_f_W: 0.086934,
        settled_steps: 13516}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.452, mean_reward: 0.004709, share_below_f_W: 0.132465,
        settled_steps: 13664}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.255, mean_reward: 0.004722, share_below_f_W: 0.12606,
        settled_steps: 13676}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.136, mean_reward: 0.004729, share_below_f_W: 0.122753,
        settled_steps: 13686}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.479, mean_reward: 0.004528, share_below_f_W: 0.159597,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.362, mean_reward: 0.004539, share_below_f_W: 0.154339,
        settled_steps: 13885}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.281, mean_reward: 0.004546, share_below_f_W: 0.15253,
        settled_steps: 13912}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 202.982, mean_reward: 0.004354, share_below_f_W: 0.172882,
        settled_steps: 14212}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 202.799, mean_reward: 0.004372, share_below_f_W: 0.165013,
        settled_steps: 14211}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.648, mean_reward: 0.004387, share_below_f_W: 0.160034,
        settled_steps: 14222}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.181, mean_reward: 0.004161, share_below_f_W: 0.178022,
        settled_steps: 14560}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 201.978, mean_reward: 0.004183, share_below_f_W: 0.170487,
        settled_steps: 14570}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 201.754, mean_reward: 0.004205, share_below_f_W: 0.164232,
        settled_steps: 14583}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 201.27, mean_reward: 0.003921, share_below_f_W: 0.180228,
        settled_steps: 14809}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 200.783, mean_reward: 0.003973, share_below_f_W: 0.166127,
        settled_steps: 14826}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.606, mean_reward: 0.004077, share_below_f_W: 0.141664,
        settled_steps: 14852}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionAnticipationNoMap-v3:
    form: front_load_line
    hook_height: 22.5
    eccentricity_offset: [0.3140853622290011, -0.8822425245760069, 3.5978481777455817, -6.5721139724731295,
      5.1295533427833995]
    eccentricity_slope: [0.03648726967690305, -0.034363157626742455]
    fit:
      seeds: [0, 12287]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 155.254, mean_reward: -0.002313, share_below_f_W: 0.093545,
        settled_steps: 195617}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 154.652, mean_reward: -0.002295, share_below_f_W: 0.089729,
        settled_steps: 196637}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 154.081, mean_reward: -0.00228, share_below_f_W: 0.086451,
        settled_steps: 197603}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 155.892, mean_reward: -0.00203, share_below_f_W: 0.078017,
        settled_steps: 197072}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 155.339, mean_reward: -0.00202, share_below_f_W: 0.074097,
        settled_steps: 197917}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 154.814, mean_reward: -0.002012, share_below_f_W: 0.072101,
        settled_steps: 198875}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 156.555, mean_reward: -0.001774, share_below_f_W: 0.061038,
        settled_steps: 198696}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 156.058, mean_reward: -0.001771, share_below_f_W: 0.058206,
        settled_steps: 199654}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 155.602, mean_reward: -0.00177, share_below_f_W: 0.055381,
        settled_steps: 200413}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 157.245, mean_reward: -0.001552, share_below_f_W: 0.041886,
        settled_steps: 200831}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 156.789, mean_reward: -0.001557, share_below_f_W: 0.039234,
        settled_steps: 201560}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 156.431, mean_reward: -0.001561, share_below_f_W: 0.037132,
        settled_steps: 202145}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 157.922, mean_reward: -0.001401, share_below_f_W: 0.020423,
        settled_steps: 202662}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 157.535, mean_reward: -0.001412, share_below_f_W: 0.018867,
        settled_steps: 203209}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 157.215, mean_reward: -0.001421, share_below_f_W: 0.017805,
        settled_steps: 203763}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 158.608, mean_reward: -0.00133, share_below_f_W: 0.004061,
        settled_steps: 204638}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 158.302, mean_reward: -0.001342, share_below_f_W: 0.003598,
        settled_steps: 205101}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 158.017, mean_reward: -0.001353, share_below_f_W: 0.003212,
        settled_steps: 205504}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 159.292, mean_reward: -0.001311, share_below_f_W: 0.0,
        settled_steps: 206579}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 159.054, mean_reward: -0.001321, share_below_f_W: 0.0,
        settled_steps: 206917}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 158.83, mean_reward: -0.001331, share_below_f_W: 0.0,
        settled_steps: 207244}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 159.965, mean_reward: -0.001294, share_below_f_W: 0.0,
        settled_steps: 208745}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 159.783, mean_reward: -0.001302, share_below_f_W: 0.0,
        settled_steps: 208993}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 159.614, mean_reward: -0.001309, share_below_f_W: 0.0,
        settled_steps: 209232}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 160.552, mean_reward: -0.001273, share_below_f_W: 8.5e-05,
        settled_steps: 210980}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 160.404, mean_reward: -0.00128, share_below_f_W: 1.4e-05,
        settled_steps: 211164}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 160.267, mean_reward: -0.001286, share_below_f_W: 0.0,
        settled_steps: 211364}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 160.565, mean_reward: -0.001273, share_below_f_W: 0.002373,
        settled_steps: 214054}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 160.438, mean_reward: -0.001279, share_below_f_W: 0.00098,
        settled_steps: 214230}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 160.31, mean_reward: -0.001285, share_below_f_W: 0.000303,
        settled_steps: 214437}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 160.095, mean_reward: -0.001291, share_below_f_W: 0.003329,
        settled_steps: 217752}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 159.928, mean_reward: -0.001298, share_below_f_W: 0.001119,
        settled_steps: 217998}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 159.763, mean_reward: -0.001306, share_below_f_W: 0.000335,
        settled_steps: 218231}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 159.415, mean_reward: -0.001317, share_below_f_W: 0.004172,
        settled_steps: 221690}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 159.186, mean_reward: -0.001327, share_below_f_W: 0.001833,
        settled_steps: 222046}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 158.968, mean_reward: -0.001337, share_below_f_W: 0.000927,
        settled_steps: 222335}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 158.57, mean_reward: -0.00139, share_below_f_W: 0.016682,
        settled_steps: 225754}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 158.06, mean_reward: -0.001408, share_below_f_W: 0.012627,
        settled_steps: 226420}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 156.677, mean_reward: -0.001461, share_below_f_W: 0.007943,
        settled_steps: 228254}
      episodes_per_round: 4096
      env_kwargs: {}
  SlopeTractionEnergy-v0:
    form: front_load_line
    hook_height: 2.5
    eccentricity_offset: [0.2970852533668542, -0.08252949384680355, 0.3103477200005252, -0.47675098237342345,
      0.2782436255565325]
    eccentricity_slope: [-0.3715940798180179, -0.013361641728141228]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 196.828, mean_reward: 0.017091, share_below_f_W: 0.0,
        settled_steps: 47376}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 195.932, mean_reward: 0.016984, share_below_f_W: 0.0,
        settled_steps: 47384}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 195.299, mean_reward: 0.016909, share_below_f_W: 0.0,
        settled_steps: 47395}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 197.625, mean_reward: 0.017365, share_below_f_W: 0.0,
        settled_steps: 47397}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 196.815, mean_reward: 0.017268, share_below_f_W: 0.0,
        settled_steps: 47400}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 196.213, mean_reward: 0.017195, share_below_f_W: 0.0,
        settled_steps: 47407}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 198.448, mean_reward: 0.017304, share_below_f_W: 0.0,
        settled_steps: 47417}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 197.678, mean_reward: 0.017212, share_below_f_W: 0.0,
        settled_steps: 47421}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 197.185, mean_reward: 0.017153, share_below_f_W: 0.0,
        settled_steps: 47426}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 199.284, mean_reward: 0.017013, share_below_f_W: 0.0,
        settled_steps: 47434}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 198.637, mean_reward: 0.016935, share_below_f_W: 0.0,
        settled_steps: 47440}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 198.152, mean_reward: 0.016876, share_below_f_W: 0.0,
        settled_steps: 47445}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.082, mean_reward: 0.016575, share_below_f_W: 0.0,
        settled_steps: 47454}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 199.55, mean_reward: 0.01651, share_below_f_W: 0.0,
        settled_steps: 47460}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 199.132, mean_reward: 0.01646, share_below_f_W: 0.0,
        settled_steps: 47464}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 200.914, mean_reward: 0.016009, share_below_f_W: 0.0,
        settled_steps: 47473}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 200.505, mean_reward: 0.01596, share_below_f_W: 0.0,
        settled_steps: 47476}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 199.983, mean_reward: 0.015897, share_below_f_W: 0.0,
        settled_steps: 47477}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 201.795, mean_reward: 0.015378, share_below_f_W: 0.000168,
        settled_steps: 47492}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.456, mean_reward: 0.015336, share_below_f_W: 0.000147,
        settled_steps: 47495}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.059, mean_reward: 0.015288, share_below_f_W: 0.000126,
        settled_steps: 47499}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.653, mean_reward: 0.014646, share_below_f_W: 0.000989,
        settled_steps: 47537}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.325, mean_reward: 0.014607, share_below_f_W: 0.000905,
        settled_steps: 47538}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.174, mean_reward: 0.014589, share_below_f_W: 0.000862,
        settled_steps: 47541}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.432, mean_reward: 0.013867, share_below_f_W: 0.002755,
        settled_steps: 47555}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.177, mean_reward: 0.013837, share_below_f_W: 0.002271,
        settled_steps: 47556}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.023, mean_reward: 0.013818, share_below_f_W: 0.002145,
        settled_steps: 47556}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.549, mean_reward: 0.01291, share_below_f_W: 0.005698,
        settled_steps: 47561}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.392, mean_reward: 0.012892, share_below_f_W: 0.004394,
        settled_steps: 47562}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.315, mean_reward: 0.012882, share_below_f_W: 0.004226,
        settled_steps: 47562}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 203.271, mean_reward: 0.011894, share_below_f_W: 0.006725,
        settled_steps: 47584}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 203.129, mean_reward: 0.011877, share_below_f_W: 0.005926,
        settled_steps: 47585}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.968, mean_reward: 0.011858, share_below_f_W: 0.005443,
        settled_steps: 47587}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.823, mean_reward: 0.010818, share_below_f_W: 0.009341,
        settled_steps: 47638}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 202.602, mean_reward: 0.010792, share_below_f_W: 0.007809,
        settled_steps: 47637}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 202.369, mean_reward: 0.010764, share_below_f_W: 0.007347,
        settled_steps: 47638}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 202.173, mean_reward: 0.009752, share_below_f_W: 0.010782,
        settled_steps: 47674}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 201.795, mean_reward: 0.009708, share_below_f_W: 0.009313,
        settled_steps: 47675}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.133, mean_reward: 0.009396, share_below_f_W: 0.007171,
        settled_steps: 47691}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionEnergy-v1:
    form: front_load_line
    hook_height: 2.5
    eccentricity_offset: [0.2970902407648833, -0.08261242365806482, 0.3109258188587833, -0.4785091110916827,
      0.2801075886516721]
    eccentricity_slope: [-0.37160768065009075, -0.013313741615959223]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 196.829, mean_reward: 0.016913, share_below_f_W: 0.011736,
        settled_steps: 47376}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 195.933, mean_reward: 0.016802, share_below_f_W: 0.003208,
        settled_steps: 47384}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 195.298, mean_reward: 0.016711, share_below_f_W: 0.001034,
        settled_steps: 47395}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 197.625, mean_reward: 0.017223, share_below_f_W: 0.025149,
        settled_steps: 47397}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 196.814, mean_reward: 0.017153, share_below_f_W: 0.009684,
        settled_steps: 47400}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 196.21, mean_reward: 0.017115, share_below_f_W: 0.004303,
        settled_steps: 47407}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 198.451, mean_reward: 0.01709, share_below_f_W: 0.056878,
        settled_steps: 47417}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 197.681, mean_reward: 0.017053, share_below_f_W: 0.027013,
        settled_steps: 47421}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 197.189, mean_reward: 0.017035, share_below_f_W: 0.015224,
        settled_steps: 47426}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 199.285, mean_reward: 0.016714, share_below_f_W: 0.113336,
        settled_steps: 47434}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 198.637, mean_reward: 0.016693, share_below_f_W: 0.07266,
        settled_steps: 47440}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 198.15, mean_reward: 0.016625, share_below_f_W: 0.047508,
        settled_steps: 47445}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 200.082, mean_reward: 0.016431, share_below_f_W: 0.168774,
        settled_steps: 47454}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 199.549, mean_reward: 0.016443, share_below_f_W: 0.131985,
        settled_steps: 47460}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 199.131, mean_reward: 0.016438, share_below_f_W: 0.10568,
        settled_steps: 47464}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 200.915, mean_reward: 0.015677, share_below_f_W: 0.227034,
        settled_steps: 47473}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 200.506, mean_reward: 0.015645, share_below_f_W: 0.198732,
        settled_steps: 47476}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 199.981, mean_reward: 0.015617, share_below_f_W: 0.163321,
        settled_steps: 47477}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 201.797, mean_reward: 0.014693, share_below_f_W: 0.299587,
        settled_steps: 47492}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 201.456, mean_reward: 0.014713, share_below_f_W: 0.274408,
        settled_steps: 47495}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 201.06, mean_reward: 0.014762, share_below_f_W: 0.247121,
        settled_steps: 47499}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 202.652, mean_reward: 0.014162, share_below_f_W: 0.404359,
        settled_steps: 47537}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 202.324, mean_reward: 0.014117, share_below_f_W: 0.38241,
        settled_steps: 47538}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 202.175, mean_reward: 0.014115, share_below_f_W: 0.371301,
        settled_steps: 47541}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 203.432, mean_reward: 0.013993, share_below_f_W: 0.352497,
        settled_steps: 47555}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 203.172, mean_reward: 0.014101, share_below_f_W: 0.343763,
        settled_steps: 47556}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 203.02, mean_reward: 0.014164, share_below_f_W: 0.338716,
        settled_steps: 47556}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 203.552, mean_reward: 0.012447, share_below_f_W: 0.573979,
        settled_steps: 47561}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 203.393, mean_reward: 0.012441, share_below_f_W: 0.561267,
        settled_steps: 47562}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 203.314, mean_reward: 0.012441, share_below_f_W: 0.555443,
        settled_steps: 47562}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 203.263, mean_reward: 0.011404, share_below_f_W: 0.421402,
        settled_steps: 47584}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 203.111, mean_reward: 0.011446, share_below_f_W: 0.412525,
        settled_steps: 47585}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 202.961, mean_reward: 0.011465, share_below_f_W: 0.403883,
        settled_steps: 47588}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 202.804, mean_reward: 0.010214, share_below_f_W: 0.368256,
        settled_steps: 47638}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 202.597, mean_reward: 0.010266, share_below_f_W: 0.356593,
        settled_steps: 47637}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 202.364, mean_reward: 0.010305, share_below_f_W: 0.342941,
        settled_steps: 47638}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 202.18, mean_reward: 0.00916, share_below_f_W: 0.346059,
        settled_steps: 47674}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 201.788, mean_reward: 0.009162, share_below_f_W: 0.322601,
        settled_steps: 47675}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 199.15, mean_reward: 0.009337, share_below_f_W: 0.167432,
        settled_steps: 47691}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionEstimation-v0:
    form: front_load_line
    hook_height: 15.0
    eccentricity_offset: [0.25296069037907376, -0.08159570412197602, 0.09751853913179598, 0.21705323474787283,
      -0.32590761975054866]
    eccentricity_slope: [-0.08378663265588644, 0.0010747978136768444]
    fit:
      seeds: [0, 767]
      max_share_below_f_W: null
      trials:
      - {hook_height: 0.0, quantile: 0.001, mean_T_D_N: 152.206, share_below_f_W: 0.000167, settled_steps: 47792}
      - {hook_height: 0.0, quantile: 0.0003, mean_T_D_N: 146.992, share_below_f_W: 2.1e-05, settled_steps: 47845}
      - {hook_height: 0.0, quantile: 0.0001, mean_T_D_N: 144.558, share_below_f_W: 2.1e-05, settled_steps: 47870}
      - {hook_height: 2.5, quantile: 0.001, mean_T_D_N: 157.841, share_below_f_W: 0.000272, settled_steps: 47764}
      - {hook_height: 2.5, quantile: 0.0003, mean_T_D_N: 153.793, share_below_f_W: 6.3e-05, settled_steps: 47802}
      - {hook_height: 2.5, quantile: 0.0001, mean_T_D_N: 150.699, share_below_f_W: 2.1e-05, settled_steps: 47841}
      - {hook_height: 5.0, quantile: 0.001, mean_T_D_N: 163.246, share_below_f_W: 0.000461, settled_steps: 47741}
      - {hook_height: 5.0, quantile: 0.0003, mean_T_D_N: 158.962, share_below_f_W: 0.000105, settled_steps: 47781}
      - {hook_height: 5.0, quantile: 0.0001, mean_T_D_N: 156.347, share_below_f_W: 4.2e-05, settled_steps: 47804}
      - {hook_height: 7.5, quantile: 0.001, mean_T_D_N: 168.792, share_below_f_W: 0.000713, settled_steps: 47711}
      - {hook_height: 7.5, quantile: 0.0003, mean_T_D_N: 164.7, share_below_f_W: 0.000147, settled_steps: 47750}
      - {hook_height: 7.5, quantile: 0.0001, mean_T_D_N: 159.944, share_below_f_W: 2.1e-05, settled_steps: 47793}
      - {hook_height: 10.0, quantile: 0.001, mean_T_D_N: 173.148, share_below_f_W: 0.00086, settled_steps: 47700}
      - {hook_height: 10.0, quantile: 0.0003, mean_T_D_N: 169.477, share_below_f_W: 0.000147, settled_steps: 47732}
      - {hook_height: 10.0, quantile: 0.0001, mean_T_D_N: 165.711, share_below_f_W: 2.1e-05, settled_steps: 47757}
      - {hook_height: 12.5, quantile: 0.001, mean_T_D_N: 176.423, share_below_f_W: 0.001027, settled_steps: 47701}
      - {hook_height: 12.5, quantile: 0.0003, mean_T_D_N: 172.842, share_below_f_W: 0.000251, settled_steps: 47727}
      - {hook_height: 12.5, quantile: 0.0001, mean_T_D_N: 169.814, share_below_f_W: 4.2e-05, settled_steps: 47749}
      - {hook_height: 15.0, quantile: 0.001, mean_T_D_N: 177.973, share_below_f_W: 0.001237, settled_steps: 47707}
      - {hook_height: 15.0, quantile: 0.0003, mean_T_D_N: 175.319, share_below_f_W: 0.000503, settled_steps: 47730}
      - {hook_height: 15.0, quantile: 0.0001, mean_T_D_N: 172.689, share_below_f_W: 0.000105, settled_steps: 47756}
      - {hook_height: 17.5, quantile: 0.001, mean_T_D_N: 177.677, share_below_f_W: 0.001382, settled_steps: 47758}
      - {hook_height: 17.5, quantile: 0.0003, mean_T_D_N: 174.934, share_below_f_W: 0.000481, settled_steps: 47791}
      - {hook_height: 17.5, quantile: 0.0001, mean_T_D_N: 172.835, share_below_f_W: 0.000125, settled_steps: 47816}
      - {hook_height: 20.0, quantile: 0.001, mean_T_D_N: 174.795, share_below_f_W: 0.001171, settled_steps: 47827}
      - {hook_height: 20.0, quantile: 0.0003, mean_T_D_N: 172.108, share_below_f_W: 0.000314, settled_steps: 47841}
      - {hook_height: 20.0, quantile: 0.0001, mean_T_D_N: 170.939, share_below_f_W: 0.000167, settled_steps: 47841}
      - {hook_height: 22.5, quantile: 0.001, mean_T_D_N: 169.441, share_below_f_W: 0.000543, settled_steps: 47850}
      - {hook_height: 22.5, quantile: 0.0003, mean_T_D_N: 167.418, share_below_f_W: 0.000209, settled_steps: 47853}
      - {hook_height: 22.5, quantile: 0.0001, mean_T_D_N: 166.457, share_below_f_W: 6.3e-05, settled_steps: 47853}
      - {hook_height: 25.0, quantile: 0.001, mean_T_D_N: 163.414, share_below_f_W: 0.00025, settled_steps: 47908}
      - {hook_height: 25.0, quantile: 0.0003, mean_T_D_N: 159.922, share_below_f_W: 4.2e-05, settled_steps: 47957}
      - {hook_height: 25.0, quantile: 0.0001, mean_T_D_N: 159.307, share_below_f_W: 2.1e-05, settled_steps: 47964}
      - {hook_height: 27.5, quantile: 0.001, mean_T_D_N: 157.107, share_below_f_W: 0.000229, settled_steps: 48003}
      - {hook_height: 27.5, quantile: 0.0003, mean_T_D_N: 152.323, share_below_f_W: 2.1e-05, settled_steps: 48047}
      - {hook_height: 27.5, quantile: 0.0001, mean_T_D_N: 149.516, share_below_f_W: 0.0, settled_steps: 48071}
      - {hook_height: 30.0, quantile: 0.001, mean_T_D_N: 150.14, share_below_f_W: 0.000229, settled_steps: 48087}
      - {hook_height: 30.0, quantile: 0.0003, mean_T_D_N: 144.14, share_below_f_W: 4.2e-05, settled_steps: 48133}
      - {hook_height: 30.0, quantile: 0.0001, mean_T_D_N: 140.768, share_below_f_W: 0.0, settled_steps: 48163}
      episodes_per_round: 256
      env_kwargs: {}
  SlopeTractionHeldOutSoil-v0:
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
        soil_pool_seed: 0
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
