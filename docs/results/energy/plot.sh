#!/usr/bin/env sh
# Regenerates the figures of this directory from the committed curves
# (run from the repository root; needs target/release/piper).
set -e
target/release/piper plot \
  --title "FetchPush-v4, SAC+HER, no demonstrations" \
  --subtitle "UTD 1, batch 256, [256,256], TD-target clip, eps 0.3; 100 eval episodes / 20k steps; seeds 42, 43 / 42; 2026-12-22, 6a47bba" \
  --series "energy prioritisation=docs/results/energy/FetchPush-v4-sac-utd1-energy-42.metrics.csv,docs/results/energy/FetchPush-v4-sac-utd1-energy-43.metrics.csv" \
  --series "uniform replay (stopped at 220k)=docs/results/energy/FetchPush-v4-sac-utd1-42.partial.metrics.csv" \
  --out docs/results/energy/push-sac-energy-ablation
target/release/piper plot \
  --title "FetchPickAndPlace-v4 and FetchSlide-v4, SAC+HER, no demonstrations" \
  --subtitle "the Push recipe (sac-reduced); 100 eval episodes / 20k steps; seed 42; stopped before 500k; 2026-12-23, ace1780" \
  --series "PickAndPlace=docs/results/energy/FetchPickAndPlace-v4-sac-utd1-energy-42.partial.metrics.csv" \
  --series "Slide=docs/results/energy/FetchSlide-v4-sac-utd1-energy-42.partial.metrics.csv" \
  --out docs/results/energy/pick-slide-sac
target/release/piper plot \
  --title "FetchPickAndPlace-v4, SAC+HER, no demonstrations, seed 42" \
  --subtitle "sac-reduced; 100 eval episodes / 20k steps; envs of ace1780 and 894c477 (2026-12-23)" \
  --series "env of ace1780=docs/results/energy/FetchPickAndPlace-v4-sac-utd1-energy-42.partial.metrics.csv" \
  --series "env of 894c477=docs/results/energy/FetchPickAndPlace-v4-sac-reduced-42.metrics.csv" \
  --out docs/results/energy/pick-sac-envs
target/release/piper plot \
  --title "FetchPush-v4, no demonstrations: CrossQ+HER beside SAC+HER" \
  --subtitle "the Push recipe (batch 256, [256,256], energy prioritisation, eps 0.3, TD clip); 100 eval episodes / 20k steps; one line per seed; 2026-12-22/23" \
  --series "CrossQ, seed 43=docs/results/energy/FetchPush-v4-crossq-energy-43.metrics.csv" \
  --series "SAC, seed 43=docs/results/energy/FetchPush-v4-sac-utd1-energy-43.metrics.csv" \
  --series "SAC UTD 2, seed 43 (stopped)=docs/results/energy/FetchPush-v4-sac-utd2-energy-43.partial.metrics.csv" \
  --series "CrossQ, seed 42=docs/results/energy/FetchPush-v4-crossq-energy-42.metrics.csv" \
  --series "SAC, seed 42=docs/results/energy/FetchPush-v4-sac-utd1-energy-42.metrics.csv" \
  --out docs/results/energy/push-crossq
target/release/piper plot \
  --title "FetchPush-v4, CrossQ+HER, no demonstrations: the goal error as an input" \
  --subtitle "reduced CrossQ recipe with and without net.goal_error; 100 eval episodes / 20k steps; one line per seed; 2026-12-23/24" \
  --series "goal error, seed 43=docs/results/energy/FetchPush-v4-crossq-goalerr-43.metrics.csv" \
  --series "without, seed 43=docs/results/energy/FetchPush-v4-crossq-energy-43.metrics.csv" \
  --series "goal error, seed 42=docs/results/energy/FetchPush-v4-crossq-goalerr-42.metrics.csv" \
  --series "without, seed 42=docs/results/energy/FetchPush-v4-crossq-energy-42.metrics.csv" \
  --out docs/results/energy/push-crossq-goal-error
target/release/piper plot \
  --title "FetchSlide-v4, no demonstrations, seed 42: CrossQ+HER beside SAC+HER" \
  --subtitle "crossq-reduced 2026-12-24; sac recipe 2026-12-23; action penalty (57f91bc) and PIPER (160a4fc) 2026-12-24; 100 eval episodes / 20k" \
  --series "CrossQ, goal error=docs/results/energy/FetchSlide-v4-crossq-goalerr-42.metrics.csv" \
  --series "SAC (stopped at 320k)=docs/results/energy/FetchSlide-v4-sac-utd1-energy-42.partial.metrics.csv" \
  --series "CrossQ, action penalty 1.0 (stopped at 136k)=docs/results/energy/FetchSlide-v4-crossq-l2-42.partial.metrics.csv" \
  --series "PIPER-CrossQ (stopped at 172k)=docs/results/energy/FetchSlide-v4-crossq-piper-42.partial.metrics.csv" \
  --out docs/results/energy/slide-crossq
target/release/piper plot \
  --title "FetchSlide-v4, CrossQ+HER (reduced), no demos: the env physics revisions" \
  --subtitle "100 eval episodes / 20k steps; rev 1: 8df1b82, ab20c13; rev 2: c923327, dd1cbc7; rev 3: 61cee5d; rev 4: 8280800; rev 5: 704c17d; 2026-12-24/25" \
  --series "rev 1, seed 42=docs/results/energy/FetchSlide-v4-crossq-goalerr-42.metrics.csv" \
  --series "rev 2, seed 42=docs/results/energy/FetchSlide-v4-crossq-pyramid-42.metrics.csv" \
  --series "rev 2, seed 42, random_eps 0.1 (stopped at 222k)=docs/results/energy/FetchSlide-v4-crossq-pyr-eps01-42.partial.metrics.csv" \
  --series "rev 2, seed 43 (stopped at 329k)=docs/results/energy/FetchSlide-v4-crossq-pyramid-43.partial.metrics.csv" \
  --series "rev 3, seed 42 (stopped at 281k)=docs/results/energy/FetchSlide-v4-crossq-soft-42.partial.metrics.csv" \
  --series "rev 3, seed 42, n_step 3 (b387935, 2026-12-25)=docs/results/energy/FetchSlide-v4-crossq-nstep3-42.metrics.csv" \
  --series "rev 4, seed 42=docs/results/energy/FetchSlide-v4-crossq-r4-42.metrics.csv" \
  --series "rev 5, seed 42=docs/results/energy/FetchSlide-v4-crossq-r5-42.metrics.csv" \
  --out docs/results/energy/slide-pyramid
target/release/piper plot \
  --title "FetchSlide-v4, CrossQ+HER, no demos, seed 42, physics revision 5: critic width" \
  --subtitle "100 eval episodes / 20k steps; the reduced preset (critics [256, 256]) and slide_crossq_wide.toml ([512, 512]); 704c17d; 2026-12-25" \
  --series "reduced preset, critics [256, 256]=docs/results/energy/FetchSlide-v4-crossq-r5-42.metrics.csv" \
  --series "critics [512, 512]=docs/results/energy/FetchSlide-v4-crossq-r5-wide-42.metrics.csv" \
  --out docs/results/energy/slide-wide-critics
target/release/piper plot \
  --title "FetchPush-v4, CrossQ+HER, no demonstrations, seed 42: the paper's physics" \
  --subtitle "crossq-reduced (goal error); paper: 0.1 kg, mu 0.5; Gymnasium: 2 kg, mu 1; 100 eval eps / 20k; rev 1 2026-12-24; rev 5 2026-12-25, paper 8550d39, Gymnasium 704c17d" \
  --series "paper physics, rev 5=docs/results/energy/FetchPush-v4-crossq-r5-paper-42.metrics.csv" \
  --series "Gymnasium physics, rev 5=docs/results/energy/FetchPush-v4-crossq-r5-42.metrics.csv" \
  --series "paper physics, rev 1=docs/results/energy/FetchPush-v4-crossq-goalerr-paper-42.metrics.csv" \
  --series "Gymnasium physics, rev 1=docs/results/energy/FetchPush-v4-crossq-goalerr-42.metrics.csv" \
  --out docs/results/energy/push-crossq-paper-physics
target/release/piper plot \
  --title "FetchPush-v4, CrossQ+HER, no demonstrations, seed 42: energy prioritisation" \
  --subtitle "crossq-reduced (goal error) with energy_share 0.5 and with uniform replay (in progress); 100 eval episodes / 20k steps; 2026-12-24" \
  --series "energy prioritisation=docs/results/energy/FetchPush-v4-crossq-goalerr-42.metrics.csv" \
  --series "uniform replay (partial)=docs/results/energy/FetchPush-v4-crossq-uniform-42.partial.metrics.csv" \
  --out docs/results/energy/push-crossq-energy-ablation
target/release/piper plot \
  --title "FetchPush-v4, CrossQ+HER (reduced), no demonstrations: env physics revisions 1, 3, 4 and 5" \
  --subtitle "100 eval episodes / 20k; rev 1 346fe4b, rev 3 61cee5d (soft contact), rev 4 d5b3bbf, 8280800 (Coriolis), rev 5 704c17d, 1c0ff1f (weld)" \
  --series "rev 5, seed 42=docs/results/energy/FetchPush-v4-crossq-r5-42.metrics.csv" \
  --series "rev 5, seed 43=docs/results/energy/FetchPush-v4-crossq-r5-43.metrics.csv" \
  --series "rev 3, seed 42=docs/results/energy/FetchPush-v4-crossq-soft-42.metrics.csv" \
  --series "rev 3, seed 43=docs/results/energy/FetchPush-v4-crossq-soft-43.metrics.csv" \
  --series "rev 4, seed 42=docs/results/energy/FetchPush-v4-crossq-r4-42.metrics.csv" \
  --series "rev 4, seed 43=docs/results/energy/FetchPush-v4-crossq-r4-43.metrics.csv" \
  --series "rev 1, seed 42=docs/results/energy/FetchPush-v4-crossq-goalerr-42.metrics.csv" \
  --series "rev 1, seed 43=docs/results/energy/FetchPush-v4-crossq-goalerr-43.metrics.csv" \
  --out docs/results/energy/push-crossq-physics
target/release/piper plot \
  --title "FetchPickAndPlace-v4, CrossQ+HER (reduced), no demonstrations, seed 42" \
  --subtitle "100 eval episodes / 20k steps; rev 1: 8df1b82 (2026-12-24); rev 3: 61cee5d (2026-12-24/25); rev 5: 6e76f60 (2026-12-25)" \
  --series "rev 1=docs/results/energy/FetchPickAndPlace-v4-crossq-goalerr-42.metrics.csv" \
  --series "rev 3=docs/results/energy/FetchPickAndPlace-v4-crossq-soft-42.metrics.csv" \
  --series "rev 5=docs/results/energy/FetchPickAndPlace-v4-crossq-r5-42.metrics.csv" \
  --out docs/results/energy/pick-crossq-physics
target/release/piper plot \
  --title "FetchPush-v4, TQC+HER, no demonstrations: the recipe beside the old reduced preset" \
  --subtitle "recipe (8550d39's preset, rev 5, 2026-12-25, 100 eval eps.) vs batch 1024, UTD 1/8 (2026-12-17 env, 50 eval eps.)" \
  --series "TQC recipe, seed 42=docs/results/energy/FetchPush-v4-tqc-recipe-42.metrics.csv" \
  --series "TQC recipe, seed 43=docs/results/energy/FetchPush-v4-tqc-recipe-43.metrics.csv" \
  --series "TQC old reduced preset, seed 42=docs/results/FetchPush-v4-tqc-weld-nodemo-42.metrics.csv" \
  --series "CrossQ reduced, seed 42 (rev 5)=docs/results/energy/FetchPush-v4-crossq-r5-42.metrics.csv" \
  --out docs/results/energy/push-tqc-recipe
