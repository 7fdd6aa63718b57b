# MOSAIC tier 2 at a budget where the learners level off (issue 37): Table I's question for
# MOSAIC w/o highlights against Preference, at 20,000 steps instead of 5,000. The budget probe
# (configs/mosaic_policies_budget_probe.yaml, 6 seeds, descriptive) found SAC on w.r at its
# plateau from step 4,000, Preference level from step 4,000 and MOSAIC w/o highlights still
# rising to step 10,000, so Table I's order at 5,000 steps (MOSAIC w/o highlights worse,
# -0.09) may be a budget effect. The same task, teacher and settings as Table I and the probe.
# Declared before the run (2026-12-24 06:59 UTC), before any of these seeds ran:
# - the one contrast, MOSAIC w/o highlights minus Preference, normalized w.R at 20,000 steps
#   (SAC on w.r at 20,000 steps the reference), its own Holm family; the bound 0.1;
# - n = 34 paired seeds (1700-1733): the probe's power.csv asks 33 for the bound at power 0.8
#   (its SD from 6 seeds, so a rough figure); held-out replication on 17 seeds (1740-1756);
# - cost: about 40 CPU-s a run, 3 runs a seed, about 35 min on 2 workers for the primary and
#   17 for the held-out seeds. If the session ends first, re-running the config resumes it.
#   nice -n 10 prefenvs run configs/mosaic_policies_20k.yaml --out runs/mosaic_policies_20k
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # a cautious person: keep away from people, not fast
conditions: [preference, mosaic_no_highlights]
contrasts: [[mosaic_no_highlights, preference]]
seeds: [1700, 1701, 1702, 1703, 1704, 1705, 1706, 1707, 1708, 1709, 1710, 1711, 1712, 1713, 1714, 1715, 1716, 1717, 1718, 1719, 1720, 1721, 1722, 1723, 1724, 1725, 1726, 1727, 1728, 1729, 1730, 1731, 1732, 1733]
total_timesteps: 20000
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
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
replication:
  seeds: [1740, 1741, 1742, 1743, 1744, 1745, 1746, 1747, 1748, 1749, 1750, 1751, 1752, 1753, 1754, 1755, 1756]
workers: 2
