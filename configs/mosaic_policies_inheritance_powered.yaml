# MOSAIC tier 2, mu inheritance at the size its own spread asks (issue 37): the same question,
# teacher, task and settings as configs/mosaic_policies_inheritance.yaml (Weighted MOSAIC with
# and without inheritance under the teacher who labels only the objectives its reasons name,
# SocialNavPaper-v0, 5,000 steps, 60 queries), on new seeds. That run (n = 30, seeds 800-829)
# found "without inheritance worse" (-0.14), not replicated on its 15 held-out seeds (power
# 0.21 there); its power.csv asks 80 paired seeds for the bound at power 0.8.
# Declared before the run (2026-12-24 04:48 UTC), before any of these seeds ran: the bound 0.1
# of the normalized return, the one contrast as the Holm family, 80 seeds (1200-1279) and a
# held-out replication on 40 seeds (1300-1339). Its primary is a new test of the earlier run's
# claim (no seed shared), and its held-out seeds test its own.
# Cost: about 8 CPU-s a run, 3 runs a seed (two learners and SAC on w.r): about 25 min on 2
# workers for both.
#   nice -n 19 prefenvs run configs/mosaic_policies_inheritance_powered.yaml --out runs/mosaic_policies_inheritance_powered
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNavPaper-v0     # goal, humans, speed, walls
    weights: [0.4, 0.4, -0.1, 0.1]         # a cautious person: reach the star, keep away from people
conditions: [weighted_mosaic, weighted_mosaic_no_inheritance]
contrasts: [[weighted_mosaic_no_inheritance, weighted_mosaic]]
seeds: [1200, 1201, 1202, 1203, 1204, 1205, 1206, 1207, 1208, 1209, 1210, 1211, 1212, 1213, 1214, 1215, 1216, 1217, 1218, 1219, 1220, 1221, 1222, 1223, 1224, 1225, 1226, 1227, 1228, 1229, 1230, 1231, 1232, 1233, 1234, 1235, 1236, 1237, 1238, 1239, 1240, 1241, 1242, 1243, 1244, 1245, 1246, 1247, 1248, 1249, 1250, 1251, 1252, 1253, 1254, 1255, 1256, 1257, 1258, 1259, 1260, 1261, 1262, 1263, 1264, 1265, 1266, 1267, 1268, 1269, 1270, 1271, 1272, 1273, 1274, 1275, 1276, 1277, 1278, 1279]
total_timesteps: 5000
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
  mention: reasons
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
# Declared before the run: 0.1 of the normalized return (the feedback-kinds bound), the only
# metric tested in the family. The raw bounds are configs/mosaic_policies.yaml's (set for the
# five-objective corridor), not calibrated for this task: read its secondary w·R and Total
# tests with that in mind.
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
replication:
  seeds: [1300, 1301, 1302, 1303, 1304, 1305, 1306, 1307, 1308, 1309, 1310, 1311, 1312, 1313, 1314, 1315, 1316, 1317, 1318, 1319, 1320, 1321, 1322, 1323, 1324, 1325, 1326, 1327, 1328, 1329, 1330, 1331, 1332, 1333, 1334, 1335, 1336, 1337, 1338, 1339]
workers: 2
