# Issue 11's ablation rows: python scripts/ablation_table.py results/issue11/ablation.yaml
# Each recipe: its config, agent-step budget and, per training seed, the full-suite evaluation files
# (evaluate.py --suite full --episodes 100 --seed S, S = 12345 / 31337).
"PPO only (the policy shipped before session 3)":
  config: configs/best.yaml
  steps: 14 M
  # one evaluation seed, the standard and unseen rows and the novel rows from two files (rows are disjoint)
  seeds: {1: [results/shipped_all.json, results/issue11/ppo_shipped_novel_s12345.json]}
"distillation, local teacher (session 3)":
  config: configs/distill.yaml
  steps: 12 M
  seeds: {1: [results/issue11/distill_full_s12345.json, results/issue11/distill_full_s31337.json]}
"+ full teacher, cups, side bias (s4 bias)":
  config: configs/cups.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s4/bias_full_s12345.json, results/issue11/s4/bias_full_s31337.json]}
"+ deep cups (s5 deepfull)":
  config: configs/deep_full.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s5/deepfull_full_s12345.json, results/issue11/s5/deepfull_full_s31337.json]}
"deepfull, distillation weight held at 2 (s5 deepbc)":
  config: configs/deep_bc.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s5/deepbc_full_s12345.json, results/issue11/s5/deepbc_full_s31337.json]}
"+ DAgger label buffer (dagger, shipped sessions 6-8)":
  config: configs/dagger.yaml
  steps: 9 M
  seeds:
    1: [results/issue11/s6/dagger_full_s12345.json, results/issue11/s6/dagger_full_s31337.json]
    2: [results/issue11/s6/dagger_s2_full_s12345.json, results/issue11/s6/dagger_s2_full_s31337.json]
    3: [results/issue11/s8/dagger_s3_full_s12345.json, results/issue11/s8/dagger_s3_full_s31337.json]
"dagger, 4x labels (s7 dagger_more)":
  config: configs/dagger_more.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s7/dagger_more_full_s12345.json, results/issue11/s7/dagger_more_full_s31337.json]}
"dagger, hard-example weights (s7 dagger_hard)":
  config: configs/dagger_hard.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s7/dagger_hard_full_s12345.json, results/issue11/s7/dagger_hard_full_s31337.json]}
"dagger, distillation off for the last 40 % (s8 ppo_tail)":
  config: configs/dagger_ppo_tail.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s8/ppo_tail_sub_s12345.json]}
"dagger + train_clutter worlds (s8 dagger_clutter)":
  config: configs/dagger_clutter.yaml
  steps: 9 M
  seeds:
    1: [results/issue11/s8/clutter_s1_sub_s12345.json, results/issue11/s8/clutter_s1_sub_s31337.json]
    2: [results/issue11/s8/clutter_s2_sub_s12345.json, results/issue11/s8/clutter_s2_sub_s31337.json]
    3: [results/issue11/s9/clutter_s3_sub_s12345.json, results/issue11/s9/clutter_s3_sub_s31337.json]
"dagger, far teacher (25 m horizon; s8 dagger_far)":
  config: configs/dagger_far.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s8/far_sub_s12345.json, results/issue11/s8/far_sub_s31337.json]}
"dagger, escape teacher (s9 dagger_escape)":
  config: configs/dagger_escape.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s9/escape_s1_sub_s12345.json, results/issue11/s9/escape_s1_sub_s31337.json]}
"dagger, deficit teacher (s9 dagger_deficit)":
  config: configs/dagger_deficit.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s9/deficit_s1_sub_s12345.json, results/issue11/s9/deficit_s1_sub_s31337.json]}
"dagger, initial exploration std 0.30 (s9 dagger_lownoise)":
  config: configs/dagger_lownoise.yaml
  steps: 9 M
  seeds: {1: [results/issue11/s9/lownoise_s1_sub_s12345.json, results/issue11/s9/lownoise_s1_sub_s31337.json]}
"dagger at 13 M agent steps (s9 dagger_13m)":
  config: configs/dagger_13m.yaml
  steps: 13 M
  seeds: {1: [results/issue11/s9/dagger13m_s1_sub_s12345.json, results/issue11/s9/dagger13m_s1_sub_s31337.json]}
"dagger_clutter at 13 M agent steps over 3 training seeds (s10; seed 2 shipped in s9)":
  config: configs/dagger_clutter_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s10/c13_s1_sub_s12345.json, results/issue11/s10/c13_s1_sub_s31337.json]
    2: [results/issue11/s9/clutter13m_s2_sub_s12345.json, results/issue11/s9/clutter13m_s2_sub_s31337.json]
    3: [results/issue11/s10/c13_s3_sub_s12345.json, results/issue11/s10/c13_s3_sub_s31337.json]
"dagger_clutter_13m + privileged critic (16 nearest spheres; s10-s11 pcritic)":
  config: configs/dagger_clutter_13m_pcritic.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s10/pcrit_s1_sub_s12345.json, results/issue11/s10/pcrit_s1_sub_s31337.json]
    2: [results/issue11/s10/pcrit_s2_sub_s12345.json, results/issue11/s10/pcrit_s2_sub_s31337.json]
    3: [results/issue11/s11/pcrit_s3_sub_s12345.json, results/issue11/s11/pcrit_s3_sub_s31337.json]
"dagger_clutter_13m + LiDAR history (scans 1, 2, 3 s ago; s10 hist)":
  config: configs/dagger_clutter_13m_hist.yaml
  steps: 13 M
  seeds: {1: [results/issue11/s10/hist_s1_sub_s12345.json, results/issue11/s10/hist_s1_sub_s31337.json]}
"dagger_clutter_13m + registered LiDAR memory (64 nearest returns of 16 scans, 4.8 s; s11 memory)":
  config: configs/dagger_clutter_13m_memory.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s11/mem_s1_sub_s12345.json, results/issue11/s11/mem_s1_sub_s31337.json]
    2: [results/issue11/s11/mem_s2_sub_s12345.json, results/issue11/s11/mem_s2_sub_s31337.json]
"dagger_clutter_13m, distillation weight held at 2.0 (s11 bchold)":
  config: configs/dagger_clutter_13m_bchold.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s11/bchold_s1_sub_s12345.json, results/issue11/s11/bchold_s1_sub_s31337.json]
    2: [results/issue11/s11/bchold_s2_sub_s12345.json, results/issue11/s11/bchold_s2_sub_s31337.json]
"dagger_clutter_13m + dense shells of small spheres (train_shells 10 %; s12 shells)":
  config: configs/dagger_shells_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s12/shells1_sub_s12345.json, results/issue11/s12/shells1_sub_s31337.json]
    2: [results/issue11/s12/shells2_sub_s12345.json, results/issue11/s12/shells2_sub_s31337.json]
"dagger_shells_13m + the consistent teacher (half-metre clearance ties, follows the side; s12 shcons)":
  config: configs/dagger_shells_consistent_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s12/shcons1_sub_s12345.json, results/issue11/s12/shcons1_sub_s31337.json]
    2: [results/issue11/s12/shcons2_sub_s12345.json, results/issue11/s12/shcons2_sub_s31337.json]
"dagger_shells_13m + the quadrant teacher (quadrant chosen first, 1 m tolerance; s12 shquad)":
  config: configs/dagger_shells_quadrant_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s12/shquad1_sub_s12345.json, results/issue11/s12/shquad1_sub_s31337.json]
    2: [results/issue11/s12/shquad2_sub_s12345.json, results/issue11/s12/shquad2_sub_s31337.json]
"dagger_shells_quadrant_13m + multiple-choice distillation on the quadrant teacher's acceptable corners (s13 corners)":
  config: configs/dagger_shells_corners_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s13/corners1_sub_s12345.json, results/issue11/s13/corners1_sub_s31337.json]
    2: [results/issue11/s13/corners2_sub_s12345.json, results/issue11/s13/corners2_sub_s31337.json]
"dagger_clutter_13m + the near teacher (the evaluation planner with a 12 m horizon; s13 near)":
  config: configs/dagger_clutter_13m_near.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s13/near1_sub_s12345.json, results/issue11/s13/near1_sub_s31337.json]
    2: [results/issue11/s13/near2_sub_s12345.json, results/issue11/s13/near2_sub_s31337.json]
    3: [results/issue11/s13/near3_sub_s12345.json, results/issue11/s13/near3_sub_s31337.json]
"dagger_clutter_13m + the peak teacher (label = the plan's first peak where the detour is steep; s14 peak)":
  config: configs/dagger_clutter_13m_peak.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s14/peak1_sub_s12345.json, results/issue11/s14/peak1_sub_s31337.json]
"dagger_shells_corners_13m with the peak_quadrant teacher (s14 pkcorners)":
  config: configs/dagger_shells_corners_peak_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s14/pkcorners1_sub_s12345.json, results/issue11/s14/pkcorners1_sub_s31337.json]
"dagger_clutter_13m + the peak_escape teacher (peak labels, escape corridors where blocked; s14 pkesc)":
  config: configs/dagger_clutter_13m_peak_escape.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s14/pkesc1_sub_s12345.json, results/issue11/s14/pkesc1_sub_s31337.json]
"dagger_shells_13m + the peak_escape teacher (s14 pkescshells)":
  config: configs/dagger_shells_peak_escape_13m.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s14/pkescshells1_sub_s12345.json, results/issue11/s14/pkescshells1_sub_s31337.json]
"spherical action: dagger_clutter_13m's distillation, annealed to 0.5 (s15 sphd)":
  config: configs/spherical_dagger.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s15/sphd1_all_s12345.json, results/issue11/s15/sphd1_all_s31337.json]
    2: [results/issue11/s15/sphd2_all_s12345.json, results/issue11/s15/sphd2_all_s31337.json]
"spherical action: the escape teacher (s15 sphde)":
  config: configs/spherical_dagger_escape.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s15/sphde1_all_s12345.json]
"spherical action: distillation annealed to 0 over the first half (s15 sphdh; seed 1 shipped since s15)":
  config: configs/spherical_dagger_half.yaml
  steps: 13 M
  seeds:
    1: [results/issue11/s15/sphdh1_all_s12345.json, results/issue11/s15/sphdh1_all_s31337.json]
    2: [results/issue11/s15/sphdh2_all_s12345.json, results/issue11/s15/sphdh2_all_s31337.json]
    3: [results/issue11/s15/sphdh3_all_s12345.json, results/issue11/s15/sphdh3_all_s31337.json]
