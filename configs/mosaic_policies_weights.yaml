# MOSAIC tier 2, the weight estimate at the policy level (issue 37: "is the gap reward
# learning or weight estimation?"): MOSAIC w/o highlights with Omega_w from the text against
# the same learner with Omega_w fixed to the true |w| / sum |w| (mosaic_oracle_weights, not a
# paper condition: a bound on what a better weight estimate could add), and both against
# Preference, at configs/mosaic_policies.yaml's task, w, budget (5,000 steps, 60 queries) and
# settings. Every run keeps its reward fits' records (reward_fits.csv, reward_fit_stops.csv).
# Declared before the run (2026-12-24 03:45 UTC), before any of these seeds ran:
# - the bound 0.1 of the normalized return; one Holm family of the three contrasts below;
#   the raw w.R and Total secondary, with configs/mosaic_policies.yaml's bounds.
# - seeds no MOSAIC policy run used (pilot 400-403, Table I 500-640 and 700-759, inheritance
#   800-844): primary 1000-1047 (n = 48), held-out replication 1100-1123 (n = 24).
# - size: configs/mosaic_policies.yaml's power.csv (its paired SDs 0.22-0.29) asks 57 paired
#   seeds for MOSAIC w/o highlights vs Preference at the bound and power 0.8; the oracle
#   contrast has no pilot, so its SD is assumed alike. First declared at n = 64 + 40 (03:45
#   UTC); cut at 04:01 UTC, before any of its runs started, to 48 + 24 so that the run ends
#   in this session (the tier-1 teachers run took longer than planned): at the assumed SD the
#   primary's power at the bound is about 0.7 and the held-out seeds' about 0.4, so a missed
#   replication is weak evidence.
# - cost: about 11 CPU-s a run, 4 runs a seed (three learners and SAC on w.r): about 26 min
#   on 2 workers.
#   nice -n 19 prefenvs run configs/mosaic_policies_weights.yaml --out runs/mosaic_policies_weights
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # a cautious person: keep away from people, not fast
conditions: [preference, mosaic_no_highlights, mosaic_oracle_weights]
contrasts:
  - [mosaic_oracle_weights, mosaic_no_highlights]
  - [mosaic_oracle_weights, preference]
  - [mosaic_no_highlights, preference]
seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023, 1024, 1025, 1026, 1027, 1028, 1029, 1030, 1031, 1032, 1033, 1034, 1035, 1036, 1037, 1038, 1039, 1040, 1041, 1042, 1043, 1044, 1045, 1046, 1047]
total_timesteps: 5000
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
mosaic:
  highlight_lambda: 0.9
  highlight_len: 10
pebble:
  max_feedback: 60
  reward_batch: 15
  num_interact: 500
  segment_len: 25
  large_batch: 5
  unsup_steps: 500
  reward_hidden: [64, 64]
  reward_max_epochs: 50
sac:
  learning_rate: 0.001
  learning_starts: 500
  batch_size: 128
  buffer_size: 100000
  net_arch: [64, 64]
eval_freq: 1000
eval_episodes: 5
# Declared before the run: 0.1 of the normalized return (the feedback-kinds bound); in the
# corridor's units about a tenth of SAC's gain over random (w·R about 370, Total about 1,000).
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
replication:
  seeds: [1100, 1101, 1102, 1103, 1104, 1105, 1106, 1107, 1108, 1109, 1110, 1111, 1112, 1113, 1114, 1115, 1116, 1117, 1118, 1119, 1120, 1121, 1122, 1123]
workers: 2
