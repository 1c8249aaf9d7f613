# Where each figure of docs/RESULTS.md comes from: the data files, the command that wrote them and
# the commit they were made with. `python -m model.evaluation.results` writes the page from these
# files; tests/evaluation/test_results.py fails when the page is stale. A new evaluation: commit its
# small CSV files under docs/evaluation/<name>/, then point an entry here at them.
- kind: ap
  title: AP on the classic views (seen / similar / novel)
  about: >-
    GraspNet-1Billion's AP (graspnetAPI's eval_grasp) on this project's synthetic views of the classic
    world, 30 scenes x 2 views per split; docs/EVALUATION.md describes the benchmark. The first
    eight rows are session 36's, on session 35's views and machine: the planner served since then
    (bfloat16 where the CPU has it), the same in float32, float32 at two other sampling seeds, bfloat16
    at one of them, fewer points in either precision (not kept), and the baseline's rows. The three
    seeds show how much one run's AP can be trusted: another seed alone moved the mean by 1.1-1.3 AP
    and one split by 2.7 (docs/lab/2026-12-25-bfloat16-and-fewer-points.md). The next three rows are
    session 35's, on views made on its machine (a new AMD EPYC) from the same seeds, one folder: the trial peer sscl_friction_facing (the fit's contact patches inside the friction
    cone; not served: it lost on the arm), the served planner, and the antipodal baseline (docs/lab/2026-12-25-the-friction-cone-and-the-lone-stone.md). The next row is session
    33's. The three after it are session 32's, on views made on session 30's machine (an AMD EPYC) from the same
    seeds: the planner served since then, the same with only its first change, and the antipodal
    baseline (docs/lab/2026-12-24-the-last-pass-filled.md). The next
    row is the planner served since session 29 (the geometric fill) on session 28's views, in
    session 28's folder; the next three rows are session 28's, on this machine's views (made from the same seeds; an Intel Xeon, where
    the network's last digits differ from the AMD machines' before, and so do some views' figures). Then
    sessions 27 and 26 on session 26's views, and then session 21's views (every split made again
    from its seeds): the bundled weights with the antipodal baseline and Contact-GraspNet in one
    folder, then the weights bundled before them. Further down, six rows on one machine's views, every method on the same views: the rank with the instance's
    confidence (session 15, docs/lab/2026-12-16-instance-confidence.md) and the refinement's
    ablation (issue #24) (the unrefined pipeline's predictions are bit for bit those of its session-12 run, whose
    scores it shows; the scorer is seeded); the older rows are of their own runs and views (the
    peers' from the issue #7 evaluation). The paper's figures are on GraspNet-1Billion, another
    benchmark: SSCL 36.55 / 28.36 / 14.01.
  splits: [seen, similar, novel]
  rows:
    - method: sscl
      label: "served since session 36 on this CPU: the network's shared MLPs in bfloat16 (precision auto; the CPU has avx512_bf16), session 35's views (session 35's and 36's AMD EPYC); paired against the next row -0.70 +- 0.33 over the 180 views"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s36_classic_bf16 --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (docs/lab/2026-12-25-bfloat16-and-fewer-points.md)"
      commit: df0834a
    - method: sscl_float32
      label: "the same planner in float32 (equal, view for view, to session 35's served rows below), the same views"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(the same folder, --methods sscl_float32)"
      commit: df0834a
    - method: sscl_float32_seed_1
      label: "session 36's noise reference: float32, the planner's sampling seed 1 instead of 0, the same views; paired against float32 at seed 0 -1.26 +- 0.59"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(the same folder, a trial peer added to model.evaluation by a session script: PlannerOptions(seed=seed + 1))"
      commit: df0834a
    - method: sscl_float32_seed_2
      label: "float32 at sampling seed 2, the same views; paired against float32 at seed 0 -1.14 +- 0.62"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(results/s36_seed2, the same way: seed + 2)"
      commit: df0834a
    - method: sscl_seed_2
      label: "bfloat16 at sampling seed 2, the same views; paired against float32 at seed 2 +0.10 +- 0.39"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(results/s36_seed2, the same way)"
      commit: df0834a
    - method: sscl_float32_15000_points
      label: "session 36's trial, not kept: float32 at 15,000 sampled points instead of 20,000 (another sample too), the same views; paired against float32 at 20,000 -1.65 +- 0.65"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(the same folder, a trial peer: PlannerOptions(num_points=15000))"
      commit: df0834a
    - method: sscl_15000_points
      label: "session 36's trial, not kept: bfloat16 at 15,000 points, the same views; paired against bfloat16 at 20,000 -0.97 +- 0.60"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(the same folder, a trial peer)"
      commit: df0834a
    - method: geometric
      label: "antipodal baseline, the same views (session 35's rows)"
      scores: docs/evaluation/issue25/s36_precision_classic/scores_graspnet.csv
      command: "(session 35's rows, copied: a learning-free method plays the same on every run)"
      commit: b8c47e0
    - method: sscl_friction_facing
      label: "session 35's trial, not served: the fit's contact patches inside the friction cone at mu 0.8 (facing 0.78), this machine's views (session 35's AMD EPYC); paired against the next row: seen -0.24 +- 0.53, similar +1.69 +- 0.57, novel +1.13 +- 0.53"
      scores: docs/evaluation/issue24/s35_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s35_classic --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,sscl_friction_facing --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0, then --methods geometric into the same folder (docs/lab/2026-12-25-the-friction-cone-and-the-lone-stone.md)"
      commit: d14e6e4
    - method: sscl
      label: "served since session 33 (the contact patches within 60 degrees), the same views (the same folder)"
      scores: docs/evaluation/issue24/s35_classic/scores_graspnet.csv
      command: "(the same folder)"
      commit: d14e6e4
    - method: geometric
      label: "antipodal baseline, the same views (the same folder)"
      scores: docs/evaluation/issue24/s35_classic/scores_graspnet.csv
      command: "(the same folder)"
      commit: b8c47e0
    - method: sscl
      label: "served since session 33 (a jaw over a face, not beside one, counts in the fit's figure at 0), the same views as the next rows (session 30's AMD EPYC); paired against the next row: seen +0.44 +- 0.16, similar +0.01 +- 0.16, novel +0.02 +- 0.16"
      scores: docs/evaluation/issue24/s33_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s33_classic --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (docs/lab/2026-12-24-piles-the-gripper-fits.md)"
      commit: cd369d2
    - method: sscl
      label: "served since session 32 (the last pass below the operating point filled; fills ranked by the least score above 0), this machine's views (session 30's AMD EPYC), with the antipodal baseline of the next rows' run"
      scores: docs/evaluation/issue24/s32_classic_fix/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s32_classic_fix --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (docs/lab/2026-12-24-the-last-pass-filled.md)"
      commit: 4763dd9
    - method: sscl
      label: "session 32: the last pass filled alone (fills still scaled by the least score, 0 where one grasp scores 0), the same views"
      scores: docs/evaluation/issue24/s32_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s32_classic --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 3d9bd24
    - method: geometric
      label: "antipodal baseline, the same views (the same run)"
      scores: docs/evaluation/issue24/s32_classic/scores_graspnet.csv
      command: "(the same run)"
      commit: 3d9bd24
    - method: sscl_geometric_fill
      label: "served since session 29 (the geometric fill: antipodal grasps where the network's list runs short), session 28's views and folder"
      scores: docs/evaluation/issue24/s29_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s29_classic_final --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,sscl_geometric_fill,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (in a copy of results/s28_classic: sscl and geometric as session 28 scored them; the peer of 57b4aa4, served since)"
      commit: 57b4aa4
    - method: sscl
      label: "served since session 28 (the sheet rank), this machine's views (an Intel Xeon), with the antipodal baseline in one folder"
      scores: docs/evaluation/issue24/s28_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s28_classic --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_sheet,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 5258980
    - method: sscl_no_sheet
      label: "the same, without the sheet rank (session 27's served planner)"
      scores: docs/evaluation/issue24/s28_classic/scores_graspnet.csv
      command: "(the same folder)"
      commit: 5258980
    - method: geometric
      label: "antipodal baseline, the same views (the same folder)"
      scores: docs/evaluation/issue24/s28_classic/scores_graspnet.csv
      command: "(the same folder)"
      commit: 5258980
    - method: sscl
      label: "served since 49a9a92 (distinct grasps tried group by group), the same views as the next rows"
      scores: docs/evaluation/issue24/s27_classic_grouped/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s27_classic_grouped --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 49a9a92
    - method: sscl
      label: "served since session 27 (the bundled weights; the crosswise fill, distinct grasps, the height rank), session 26's views, with the antipodal baseline in one folder"
      scores: docs/evaluation/issue24/s27_classic_final/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s27_classic_final --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: fa2ce79
    - method: geometric
      label: "antipodal baseline, the same views (the same folder)"
      scores: docs/evaluation/issue24/s27_classic_final/scores_graspnet.csv
      command: "(the same folder)"
      commit: fa2ce79
    - method: contact_graspnet
      label: "Contact-GraspNet, the same views (the same folder: the same command with --methods sscl,geometric,contact_graspnet adds it)"
      scores: docs/evaluation/issue24/s27_classic_final/scores_graspnet.csv
      command: "(the same folder)"
      commit: 3ae7c4f
    - method: sscl_distinct
      label: "session 27: the crosswise fill with distinct grasps (a 3 cm pose-NMS after the fit; the peer of 14a9924, served since fa2ce79 with the height rank), the same views"
      scores: docs/evaluation/issue24/s27_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s27_classic --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl,sscl_distinct,sscl_no_crosswise --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 14a9924
    - method: sscl
      label: "session 27: the crosswise fill alone (served at c5f7632-14a9924), the same run"
      scores: docs/evaluation/issue24/s27_classic/scores_graspnet.csv
      command: "(the same run)"
      commit: 14a9924
    - method: sscl_no_crosswise
      label: "session 27: neither (the planner served before session 27), the same run"
      scores: docs/evaluation/issue24/s27_classic/scores_graspnet.csv
      command: "(the same run)"
      commit: 14a9924
    - method: sscl
      label: "bundled since session 22: the midpoint (halfway between the weights bundled before and more_scenes_1200, threshold 0.9), session 21's views, every method in one folder"
      scores: docs/evaluation/issue23/s22_classic_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_ssn2_mid --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mid_A05/sscl.safetensors (commit 3dbfd41), then, in a copy of that folder, the same command with --out results/s22_classic_mid_peers --methods sscl,geometric,contact_graspnet (it adds the missing methods; commit b5cf96d); runs/mid_A05 is the bundled file's tensors and operating point bit for bit"
      commit: 3dbfd41, b5cf96d
    - method: geometric
      label: "antipodal baseline, the same views (the same folder)"
      scores: docs/evaluation/issue23/s22_classic_bundled/scores_graspnet.csv
      command: "(the same folder)"
      commit: b5cf96d
    - method: contact_graspnet
      label: "Contact-GraspNet, the same views (the same folder)"
      scores: docs/evaluation/issue23/s22_classic_bundled/scores_graspnet.csv
      command: "(the same folder)"
      commit: b5cf96d
    - method: sscl
      label: "session 26: candidate s26_grid_mix_1200 (the bundled weights continued 1,200 steps, half the views' normals from the image grid, served with them; not bundled), the same views made again from their seeds"
      scores: docs/evaluation/issue25/s26_classic_grid/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_classic_grid --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/s26_grid_mix_1200/card/sscl.safetensors (model/weights/candidates/s26_grid_mix_1200/sscl.safetensors)"
      commit: 7f4844a
    - method: sscl
      label: "session 26: its control s26_kd_1200 (the same run with the k-d tree's normals; not bundled), the same views"
      scores: docs/evaluation/issue25/s26_classic_kd/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_classic_kd --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights runs/s26_kd_1200/card/sscl.safetensors"
      commit: 7f4844a
    - method: sscl
      label: "session 26: the bundled weights again, the same views (within 0.35 of session 22's run of them, first row)"
      scores: docs/evaluation/issue25/s26_classic_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_classic_bundled --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl,sscl_crosswise"
      commit: 7f4844a
    - method: sscl_crosswise
      label: "session 26: the bundled weights with a view short of grasps filled by its candidates turned crosswise (PlannerOptions.crosswise_fill; off by default this session), the same run"
      scores: docs/evaluation/issue25/s26_classic_bundled/scores_graspnet.csv
      command: "(the same run)"
      commit: 7f4844a
    - method: sscl_min_foreground
      label: "the bundled weights with a per-view foreground floor (a view short of 1,000 foreground points takes its 1,000 most probable above 0.5; chosen on validation views; not kept), the same views"
      scores: docs/evaluation/issue24/s22_min_foreground_classic/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s22_classic_minfg --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --methods sscl,sscl_min_foreground --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mid_A05/sscl.safetensors, in a copy of results/s22_classic_mid_peers (its sscl rows are the first row's)"
      commit: b83cf24
    - method: sscl
      label: "bundled in sessions 17-21 (threshold 0.9), session 21's views (regenerated from their seeds)"
      scores: docs/evaluation/issue23/s21_classic_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_ssn2_bundled --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 3dbfd41
    - method: sscl
      label: "sscl, the weights bundled since session 17 (session 16's run continued 1,800 steps; foreground threshold 0.9, chosen by validation AP), refined, confidence ^ 10, the same views"
      scores: docs/evaluation/issue23/s17_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s17_fg09_classic --data data --splits seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/s16_fg/candidate_fg0.9.safetensors; novel: python -m model.evaluation --out results/s16_fg09 --data data --splits novel (the same options and weights; at f85ff3c). Those weights are the bundled file's tensors and operating point bit for bit"
      commit: cb747f0
    - method: sscl
      label: "the same weights at the card's most accurate foreground threshold, 0.95 (not kept), the same views"
      scores: docs/evaluation/issue23/s16_continued/scores_graspnet.csv
      command: python -m model.evaluation --out results/s16_more --data data --splits novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/varied_more_1800/sscl.safetensors (then a candidate; its tensors are the bundled ones)
      commit: 14dc294
    - method: sscl
      label: "candidate mixed_1400 (session 17: the bundled weights continued 1,400 steps with classic-world views mixed in, foreground threshold 0.9; not bundled: wild AP fell), the same views"
      scores: docs/evaluation/issue23/s17_mixed/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s17_mixed --data data --splits wild,novel --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mixed_1400/card/sscl.safetensors, then the same with --splits seen,similar (docs/lab/2026-12-17-the-run-continued.md)"
      commit: e40666f
    - method: sscl
      label: "candidate sem_per_point_1200 (session 18: the bundled weights continued 1,200 steps with the semantic loss as a per-point mean, foreground threshold 0.3 by validation AP; not bundled: AP fell on every split), the same views"
      scores: docs/evaluation/issue23/s18_semantic_per_point/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s18_spp --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/sem_per_point_1200/fg/fg0.3.safetensors, then the same with --splits novel,seen,similar (those weights are model/weights/candidates/sem_per_point_1200's; docs/lab/2026-12-17-decoding-and-support.md)"
      commit: 8114cf6
    - method: sscl
      label: "the weights bundled before (sessions 12-16, 8215f8d), refined, ranked by the fit and the instance's confidence ^ 10, the same views"
      scores: docs/evaluation/issue24/confidence/scores_graspnet.csv
      command: python -m model.evaluation --out results/s15_conf10 --data data --splits wild,novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: a3449e0
    - method: sscl
      label: "the weights bundled before at confidence ^ 30 (not kept: chosen on val_varied alone)"
      scores: docs/evaluation/issue24/confidence30/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s15_conf --data data --splits wild,novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (PlannerOptions.instance_confidence_power 30)"
      commit: f17f88b
    - method: sscl
      label: "sscl, refined and ranked by the fit (session 13)"
      scores: docs/evaluation/issue24/ranked/scores_graspnet.csv
      command: python -m model.evaluation --out results/s13_sscl --data data --splits seen,novel,similar,wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: 338a176
    - method: sscl
      label: sscl without the refinement (sscl_unrefined; the same weights and views)
      scores: docs/evaluation/issue23/classic_fg09/scores_graspnet.csv
      command: "python -m model.evaluation --out results/classic_fg0.9 --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights runs/fg_0.9.safetensors (the bundled weights as recalibrated, before the refinement was the default; at 338a176 --methods sscl_unrefined gives the same predictions)"
      commit: 8215f8d
    - method: geometric
      label: antipodal baseline, the same views
      scores: docs/evaluation/issue24/peers_classic/scores_graspnet.csv
      command: python -m model.evaluation --out results/s13_ranked --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --methods geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: 338a176
    - method: contact_graspnet
      label: Contact-GraspNet, the same views (seen only; similar and novel not rerun)
      scores: docs/evaluation/issue24/peers_classic/scores_graspnet.csv
      command: python -m model.evaluation --out results/s13_ranked --data data --splits seen --scenes 30 --views-per-scene 2 --methods contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --workers 1 (into the same folder, after)
      commit: aa6c813
    - method: sscl
      label: sscl, the same weights at foreground threshold 0.5, the same views (seen only)
      scores: docs/evaluation/issue23/classic_fg05/scores_graspnet.csv
      command: python -m model.evaluation --out results/classic_fg0.5 --data data --splits seen --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights runs/fg_0.5.safetensors
      commit: 8215f8d
    - method: sscl
      label: sscl (bundled weights at foreground threshold 0.5, session 11's views)
      scores: docs/evaluation/issue23/classic_unit05/scores_graspnet.csv
      command: python -m model.evaluation --out results/classic_unit05 --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights model/weights/candidates/varied_height_unit05/sscl.safetensors (the weights bundled since, the same file)
      commit: fe2afc7
    - method: sscl
      label: sscl, the weights bundled before (711096f), rerun with the seeded scorer
      scores: docs/evaluation/issue23/classic10_bundled/scores_graspnet.csv
      command: python -m model.evaluation --out results/classic10_bundled --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl
      commit: f7aa03f
    - method: sscl
      label: sscl, the first varied-world candidate (height in metres; not bundled)
      scores: docs/evaluation/issue23/classic23/scores_graspnet.csv
      command: python -m model.evaluation --out results/classic23 --data data --splits seen,similar,novel --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights model/weights/candidates/varied_height/sscl.safetensors
      commit: f7aa03f
    - method: sscl
      label: sscl, the weights bundled before (the issue 15 run)
      scores: docs/evaluation/issue15/normal_prior/scores_graspnet.csv
      command: python -m model.evaluation --out results/eval20 --scenes 30 --views-per-scene 2 --methods sscl --scorer fast --stages ap --ablation-steps 0 --sim-scenes 0
      commit: 711096f
    - method: geometric
      label: antipodal baseline
      scores: docs/evaluation/scores_graspnet.csv
      command: python -m model.evaluation --out results/eval --scenes 30 --views-per-scene 2 --stages ap
      commit: 4fa60b3
    - method: contact_graspnet
      label: Contact-GraspNet
      scores: docs/evaluation/scores_graspnet.csv
      command: python -m model.evaluation --out results/eval --scenes 30 --views-per-scene 2 --stages ap
      commit: 4fa60b3
- kind: ap
  title: AP on the wild views (held-out families, supports, cameras and sensors)
  about: >-
    The same AP on 60 views of the `wild` split (docs/DATA.md: held-out object families, bins and
    large tables, pedestals, far cameras, noiseless and ToF sensors), every method in one run.
    The scorer's object points are now sampled with a fixed seed (before: about 0.4 AP of noise between reruns).
    The first three rows are session 36's, on session 35's machine's views: the served planner in bfloat16 and in float32, and the antipodal baseline (docs/lab/2026-12-25-bfloat16-and-fewer-points.md).
    The next two rows are session 34's, on session 32's views (docs/lab/2026-12-25-the-friction-cone-and-the-lone-stone.md).
    The next three rows are session 32's, on that machine's views (docs/lab/2026-12-24-the-last-pass-filled.md).
    Further down, the rank with the instance's confidence (session 15) and the refinement's ablation (issue #24) on the views of session 12's run.
  splits: [wild]
  rows:
    - method: sscl
      label: "served since session 36 on this CPU (bfloat16), session 35's machine's views; paired against the next row -0.19 +- 0.45 (val_classic +0.36 +- 0.58, val_varied -0.51 +- 0.55 on the validation views of the same run)"
      scores: docs/evaluation/issue25/s36_precision_wild_val/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s36_more_bf16 --data data --splits wild,val_classic,val_varied --scenes 30 --views-per-scene 2 --methods sscl,sscl_float32 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: df0834a
    - method: sscl_float32
      label: "the same planner in float32, the same views"
      scores: docs/evaluation/issue25/s36_precision_wild_val/scores_graspnet.csv
      command: "(the same run)"
      commit: df0834a
    - method: geometric
      label: "antipodal baseline, the same views"
      scores: docs/evaluation/issue25/s36_precision_wild_val/scores_graspnet.csv
      command: "(the same folder, --methods geometric)"
      commit: df0834a
    - method: sscl
      label: "served since session 33 (a jaw over a face counts at 0), session 32's views; paired against the next-but-one row +0.08 +- 0.24"
      scores: docs/evaluation/issue23/s34_wild/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s34_wild --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_open_unseen --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: a839323
    - method: sscl_open_unseen
      label: "session 34's trial, not kept: the jaw of an unseen side opened to the widest (RefineConfig.open_unseen of d14e6e4), the same views"
      scores: docs/evaluation/issue23/s34_wild/scores_graspnet.csv
      command: "(the same run)"
      commit: a839323
    - method: sscl
      label: "served in session 32 (the last pass filled; fills ranked by the least score above 0), session 32's views (session 30's AMD EPYC), with the antipodal baseline of the next rows' run"
      scores: docs/evaluation/issue23/s32_wild_fix/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s32_wild_fix --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 4763dd9
    - method: sscl
      label: "session 32: the last pass filled alone, the same views"
      scores: docs/evaluation/issue23/s32_wild/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s32_wild --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 3d9bd24
    - method: geometric
      label: "antipodal baseline, the same views (the same run)"
      scores: docs/evaluation/issue23/s32_wild/scores_graspnet.csv
      command: "(the same run)"
      commit: 3d9bd24
    - method: sscl_geometric_fill
      label: "served since session 29 (the geometric fill), session 28's views and folder"
      scores: docs/evaluation/issue23/s29_wild/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s29_wild_final --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_geometric_fill,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (in a copy of results/s28_wild; the peer of 57b4aa4, served since)"
      commit: 57b4aa4
    - method: sscl
      label: "served since session 28 (the sheet rank: instances that are thin upright sheets rank lower), this machine's views (an Intel Xeon: the network's last digits differ from session 27's AMD, so do some views' figures), every method in one run"
      scores: docs/evaluation/issue23/s28_wild/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s28_wild --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_sheet,sscl_no_guard,geometric --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 5258980
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s28_wild/scores_graspnet.csv
      command: "(the same run)"
      commit: 5258980
    - method: sscl_no_sheet
      label: "the same, without the sheet rank (session 27's served planner)"
      scores: docs/evaluation/issue23/s28_wild/scores_graspnet.csv
      command: "(the same run)"
      commit: 5258980
    - method: geometric
      label: "antipodal baseline, the same views (the same run)"
      scores: docs/evaluation/issue23/s28_wild/scores_graspnet.csv
      command: "(the same run)"
      commit: 5258980
    - method: sscl
      label: "served since 49a9a92 (distinct grasps tried group by group), the same views as the next rows"
      scores: docs/evaluation/issue23/s27_wild_grouped/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s27_wild_grouped --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 49a9a92
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s27_wild_grouped/scores_graspnet.csv
      command: "(the same run)"
      commit: 49a9a92
    - method: sscl
      label: "served since session 27 (the bundled weights; the crosswise fill, distinct grasps, the height rank), session 26's views, every method in one run"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s27_wild_final --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard,sscl_no_distinct,sscl_no_height,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: fa2ce79
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "(the same run)"
      commit: fa2ce79
    - method: sscl_no_distinct
      label: "the same, without distinct grasps"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "(the same run)"
      commit: fa2ce79
    - method: sscl_no_height
      label: "the same, without the height rank"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "(the same run)"
      commit: fa2ce79
    - method: geometric
      label: "antipodal baseline, the same views (the same run)"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "(the same run)"
      commit: fa2ce79
    - method: contact_graspnet
      label: "Contact-GraspNet, the same views (the same run)"
      scores: docs/evaluation/issue23/s27_wild_final/scores_graspnet.csv
      command: "(the same run)"
      commit: fa2ce79
    - method: sscl
      label: "bundled since session 22 (the midpoint of the weights bundled before and more_scenes_1200, threshold 0.9), session 21's views, every method in one run"
      scores: docs/evaluation/issue23/s22_wild_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s22_wild_mid_peers --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mid_A05/sscl.safetensors, then the same command with --methods sscl,sscl_no_guard,sscl_no_color,geometric,contact_graspnet into the same folder (it adds the missing method); runs/mid_A05 is the bundled file's tensors and operating point bit for bit (docs/lab/2026-12-18-more-scenes-and-the-midpoint.md)"
      commit: b5cf96d
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s22_wild_bundled/scores_graspnet.csv
      command: "(the same run)"
      commit: b5cf96d
    - method: sscl_no_color
      label: "the same, colour removed"
      scores: docs/evaluation/issue23/s22_wild_bundled/scores_graspnet.csv
      command: "(the same run)"
      commit: b5cf96d
    - method: geometric
      label: "antipodal baseline, the same views (the same run)"
      scores: docs/evaluation/issue23/s22_wild_bundled/scores_graspnet.csv
      command: "(the same run)"
      commit: b5cf96d
    - method: contact_graspnet
      label: "Contact-GraspNet, the same views (the same run)"
      scores: docs/evaluation/issue23/s22_wild_bundled/scores_graspnet.csv
      command: "(the same run)"
      commit: b5cf96d
    - method: sscl
      label: "session 26: the bundled weights again, on the views made again from their seeds (54 of 60 views score as in session 22's run; the other 6 moved with the code since)"
      scores: docs/evaluation/issue25/s26_wild_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_wild_bundled --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 7f4844a
    - method: sscl
      label: "session 26: candidate s26_grid_mix_1200 (the bundled weights continued 1,200 steps, half the views' normals from the image grid, served with them; threshold 0.9; not bundled: classic AP fell), the same views"
      scores: docs/evaluation/issue25/s26_wild_grid/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_wild_grid --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/s26_grid_mix_1200/card/sscl.safetensors (model/weights/candidates/s26_grid_mix_1200/sscl.safetensors)"
      commit: 7f4844a
    - method: sscl_no_guard
      label: "the same candidate, support guard off"
      scores: docs/evaluation/issue25/s26_wild_grid/scores_graspnet.csv
      command: "(the same run)"
      commit: 7f4844a
    - method: sscl
      label: "session 26: its control s26_kd_1200 (the same run with the k-d tree's normals; threshold 0.9; not bundled), the same views"
      scores: docs/evaluation/issue25/s26_wild_kd/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_wild_kd --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/s26_kd_1200/card/sscl.safetensors"
      commit: 7f4844a
    - method: sscl_crosswise
      label: "session 26: the bundled weights with a view short of grasps filled by its candidates turned crosswise (PlannerOptions.crosswise_fill; off by default this session), the same views"
      scores: docs/evaluation/issue24/s26_wild_crosswise/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s26_wild_bundled_cw --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_crosswise --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0, in a copy of results/s26_wild_bundled (its sscl rows are the bundled row's above)"
      commit: 7f4844a
    - method: sscl_min_foreground
      label: "the bundled weights with the per-view foreground floor of 1,000 points (not kept), the same views"
      scores: docs/evaluation/issue24/s22_min_foreground_wild/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s22_wild_minfg --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_min_foreground --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mid_A05/sscl.safetensors, in a copy of results/s22_wild_mid_peers"
      commit: b83cf24
    - method: sscl
      label: "bundled in sessions 17-21 (threshold 0.9), the same views (regenerated from their seeds: the same AP on 60 of 60 views as session 19's)"
      scores: docs/evaluation/issue23/s21_wild_bundled/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_wild_bundled --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (docs/lab/2026-12-18-more-scenes-and-the-midpoint.md)"
      commit: d7d7c17
    - method: sscl
      label: "candidate more_scenes_1200 (session 21: the bundled recipe continued 1,200 steps on 957 train_varied scenes, 2.1x before; threshold 0.7 by validation AP; not bundled: wild AP fell)"
      scores: docs/evaluation/issue23/s21_wild_A/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_wild_A --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/more_scenes_1200/fg0.7/sscl.safetensors (model/weights/candidates/more_scenes_1200 recalibrated at 0.7)"
      commit: d7d7c17
    - method: sscl
      label: "more_scenes_1200's seed replicate (seed 1, the only change; threshold 0.7 as that run's; not bundled): the run-to-run difference"
      scores: docs/evaluation/issue23/s21_wild_seed1/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_wild_seed1 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/more_scenes_seed1_1200/card/sscl.safetensors"
      commit: c3b69a7
    - method: sscl
      label: "candidate more_scenes_lr1e4_1200 (the same at peak lr 1e-4; threshold 0.9; not bundled: wild AP fell)"
      scores: docs/evaluation/issue23/s21_wild_B/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_wild_B --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/more_scenes_lr1e4_1200/card/sscl.safetensors"
      commit: d7d7c17
    - method: sscl
      label: "the midpoint in session 21's run (halfway between the weights then bundled and more_scenes_1200, model.training.interpolate, no training; threshold 0.9; bundled since session 22)"
      scores: docs/evaluation/issue23/s21_wild_mid/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s21_wild_mid --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mid_A05/sscl.safetensors"
      commit: d7d7c17
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s21_wild_mid/scores_graspnet.csv
      command: "(the same run)"
      commit: d7d7c17
    - method: sscl
      label: "candidate offsupport4_plain_1200 (session 20: the bundled recipe continued 1,200 steps with the background off the support weighted 4, without the per-point mean; foreground threshold 0.3 by validation AP; not bundled: wild AP fell), session 19's views"
      scores: docs/evaluation/issue23/s20_offsupport4_plain_fg03/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s20_wild_A --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/offsupport4_plain_1200/fg0.3.safetensors (the run's card at threshold 0.3, chosen by validation AP; docs/lab/2026-12-17-the-weighting-alone.md)"
      commit: 145c553
    - method: sscl_no_guard
      label: "the same, support guard off"
      scores: docs/evaluation/issue23/s20_offsupport4_plain_fg03/scores_graspnet.csv
      command: (the same run)
      commit: 145c553
    - method: geometric
      label: "antipodal baseline, session 19's views (the same run)"
      scores: docs/evaluation/issue23/s20_offsupport4_plain_fg03/scores_graspnet.csv
      command: (the same run)
      commit: 145c553
    - method: contact_graspnet
      label: "Contact-GraspNet, session 19's views (the same run)"
      scores: docs/evaluation/issue23/s20_offsupport4_plain_fg03/scores_graspnet.csv
      command: (the same run)
      commit: 145c553
    - method: sscl
      label: "candidate offsupport4_1200 (session 19: the control below with the background off the support weighted 4 in the semantic loss, foreground threshold 0.3 as the control's; not bundled: wild AP fell), session 19's views"
      scores: docs/evaluation/issue23/s19_offsupport4_fg03/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s19_wild_os4 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/offsupport4_1200/sscl.safetensors (docs/lab/2026-12-17-grouping-and-the-hard-background.md)"
      commit: 4afcfc0
    - method: sscl
      label: "the same candidate at threshold 0.2 (validation AP 0.06 higher than at 0.3: a tie), session 19's views"
      scores: docs/evaluation/issue23/s19_offsupport4_fg02/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s19_wild_os4_fg02 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/offsupport4_1200/fg0.2.safetensors (the candidate's tensors, threshold 0.2)"
      commit: 4afcfc0
    - method: sscl
      label: "control sem_per_point_1200 (threshold 0.3), session 19's views"
      scores: docs/evaluation/issue23/s19_semantic_per_point_new_machine/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s19_wild_spp --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/sem_per_point_1200/sscl.safetensors"
      commit: 4afcfc0
    - method: sscl
      label: "the weights bundled since session 17, session 19's views (every split generated again on a new machine from its seeds)"
      scores: docs/evaluation/issue23/s19_bundled_new_machine/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s19_wild --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0"
      commit: 4afcfc0
    - method: sscl
      label: "sscl, the weights bundled since session 17 (foreground threshold 0.9), refined, confidence ^ 10"
      scores: docs/evaluation/issue23/s17_bundled/scores_graspnet.csv
      command: python -m model.evaluation --out results/s17_wild --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard,sscl_no_color --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: cb747f0
    - method: sscl_no_guard
      label: the same, support guard off
      scores: docs/evaluation/issue23/s17_bundled/scores_graspnet.csv
      command: (the same run)
      commit: cb747f0
    - method: sscl_no_color
      label: the same, colour removed
      scores: docs/evaluation/issue23/s17_bundled/scores_graspnet.csv
      command: (the same run)
      commit: cb747f0
    - method: sscl
      label: "the same weights at the card's most accurate foreground threshold, 0.95 (not kept), the same views"
      scores: docs/evaluation/issue23/s16_continued/scores_graspnet.csv
      command: python -m model.evaluation --out results/s16_more --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_guard --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/varied_more_1800/sscl.safetensors (then a candidate)
      commit: 14dc294
    - method: sscl_no_guard
      label: the same at 0.95, support guard off
      scores: docs/evaluation/issue23/s16_continued/scores_graspnet.csv
      command: (the same run)
      commit: 14dc294
    - method: sscl
      label: "candidate mixed_1400 (session 17: the bundled weights continued 1,400 steps with classic-world views mixed in, foreground threshold 0.9; not bundled: wild AP fell), the same views"
      scores: docs/evaluation/issue23/s17_mixed/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s17_mixed --data data --splits wild,novel --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/mixed_1400/card/sscl.safetensors, then the same with --splits seen,similar (docs/lab/2026-12-17-the-run-continued.md)"
      commit: e40666f
    - method: sscl
      label: "candidate sem_per_point_1200 (session 18: the bundled weights continued 1,200 steps with the semantic loss as a per-point mean, foreground threshold 0.3 by validation AP; not bundled: AP fell on every split), the same views"
      scores: docs/evaluation/issue23/s18_semantic_per_point/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s18_spp --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights runs/sem_per_point_1200/fg/fg0.3.safetensors, then the same with --splits novel,seen,similar (those weights are model/weights/candidates/sem_per_point_1200's; docs/lab/2026-12-17-decoding-and-support.md)"
      commit: 8114cf6
    - method: sscl
      label: "the weights bundled before (sessions 12-16, 8215f8d), refined, ranked by the fit and the instance's confidence ^ 10"
      scores: docs/evaluation/issue24/confidence/scores_graspnet.csv
      command: python -m model.evaluation --out results/s15_conf10 --data data --splits wild,novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: a3449e0
    - method: sscl_no_color
      label: the weights bundled before, colour removed
      scores: docs/evaluation/issue24/confidence/scores_graspnet.csv
      command: python -m model.evaluation --out results/s15_conf10 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl_no_color --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (into the same folder, after)
      commit: a3449e0
    - method: sscl
      label: "the weights bundled before at confidence ^ 30 (not kept)"
      scores: docs/evaluation/issue24/confidence30/scores_graspnet.csv
      command: "python -m model.evaluation --out results/s15_conf --data data --splits wild,novel,seen,similar --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (PlannerOptions.instance_confidence_power 30)"
      commit: f17f88b
    - method: sscl
      label: "sscl, refined and ranked by the fit (session 13)"
      scores: docs/evaluation/issue24/ranked/scores_graspnet.csv
      command: python -m model.evaluation --out results/s13_sscl --data data --splits seen,novel,similar,wild --scenes 30 --views-per-scene 2 --methods sscl --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: 338a176
    - method: sscl_no_color
      label: the same, colour removed
      scores: docs/evaluation/issue24/ranked/scores_graspnet.csv
      command: python -m model.evaluation --out results/s13_sscl --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl_no_color --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 (into the same folder, after)
      commit: 338a176
    - method: sscl
      label: sscl without the refinement (bundled weights, foreground threshold 0.9; the views as regenerated in session 12)
      scores: docs/evaluation/issue23/wild_fg09_all/scores_graspnet.csv
      command: python -m model.evaluation --out results/wild_fg09_all --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_color,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: 8215f8d
    - method: sscl_no_color
      label: the same, colour removed
      scores: docs/evaluation/issue23/wild_fg09_all/scores_graspnet.csv
      command: (the same run)
      commit: 8215f8d
    - method: geometric
      label: antipodal baseline
      scores: docs/evaluation/issue23/wild_fg09_all/scores_graspnet.csv
      command: (the same run)
      commit: 8215f8d
    - method: contact_graspnet
      label: Contact-GraspNet
      scores: docs/evaluation/issue23/wild_fg09_all/scores_graspnet.csv
      command: (the same run)
      commit: 8215f8d
    - method: sscl
      label: sscl, the same weights at foreground threshold 0.5, the same views
      scores: docs/evaluation/issue23/wild_fg05/scores_graspnet.csv
      command: python -m model.evaluation --out results/wild_fg0.5 --data data --splits wild --scenes 30 --views-per-scene 2 --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --methods sscl --weights runs/fg_0.5.safetensors
      commit: 8215f8d
    - method: sscl
      label: sscl (bundled weights at foreground threshold 0.5, session 11's views)
      scores: docs/evaluation/issue23/wild_unit05/scores_graspnet.csv
      command: python -m model.evaluation --out results/wild_unit05 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_color --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/varied_height_unit05/sscl.safetensors (the weights bundled since)
      commit: fe2afc7
    - method: sscl_no_color
      label: the bundled weights, colour removed
      scores: docs/evaluation/issue23/wild_unit05/scores_graspnet.csv
      command: (the same run)
      commit: fe2afc7
    - method: sscl
      label: sscl, the weights bundled before (711096f)
      scores: docs/evaluation/issue23/wild10_bundled/scores_graspnet.csv
      command: python -m model.evaluation --out results/wild10_bundled --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0
      commit: f7aa03f
    - method: sscl
      label: sscl, the first varied-world candidate (height in metres; not bundled)
      scores: docs/evaluation/issue23/wild23/scores_graspnet.csv
      command: python -m model.evaluation --out results/wild23 --data data --splits wild --scenes 30 --views-per-scene 2 --methods sscl,sscl_no_color,geometric,contact_graspnet --stages ap --scorer graspnet --ablation-steps 0 --sim-scenes 0 --weights model/weights/candidates/varied_height/sscl.safetensors
      commit: f7aa03f
    - method: sscl_no_color
      label: the first candidate, colour removed
      scores: docs/evaluation/issue23/wild23/scores_graspnet.csv
      command: (the same run)
      commit: f7aa03f
    - method: geometric
      label: antipodal baseline
      scores: docs/evaluation/issue23/wild23/scores_graspnet.csv
      command: (the same run; identical in the bundled weights' run, the scorer is seeded)
      commit: f7aa03f
    - method: contact_graspnet
      label: Contact-GraspNet
      scores: docs/evaluation/issue23/wild23/scores_graspnet.csv
      command: (the same run)
      commit: f7aa03f
- kind: world
  title: Where the grasps land on the wild views
  about: >-
    Per view, the share of a method's best 50 grasps that have an object point between the jaws, and
    the share of the support and background points the SSCL segmentation head labels object
    (model.evaluation.world_figures); means over the views of the AP run above.
  files: [docs/evaluation/issue25/s36_precision_wild_val/world_figures.csv, docs/evaluation/issue23/s34_wild/world_figures.csv, docs/evaluation/issue23/s32_wild_fix/world_figures.csv, docs/evaluation/issue23/s32_wild/world_figures.csv, docs/evaluation/issue23/s29_wild/world_figures.csv, docs/evaluation/issue23/s28_wild/world_figures.csv, docs/evaluation/issue23/s27_wild_grouped/world_figures.csv, docs/evaluation/issue23/s27_wild_final/world_figures.csv, docs/evaluation/issue24/s26_wild_crosswise/world_figures.csv, docs/evaluation/issue25/s26_wild_grid/world_figures.csv, docs/evaluation/issue25/s26_wild_kd/world_figures.csv, docs/evaluation/issue25/s26_wild_bundled/world_figures.csv, docs/evaluation/issue23/s22_wild_bundled/world_figures.csv, docs/evaluation/issue23/s21_wild_bundled/world_figures.csv, docs/evaluation/issue23/s21_wild_A/world_figures.csv, docs/evaluation/issue23/s21_wild_B/world_figures.csv, docs/evaluation/issue23/s21_wild_mid/world_figures.csv, docs/evaluation/issue23/s20_offsupport4_plain_fg03/world_figures.csv, docs/evaluation/issue23/s19_offsupport4_fg03/world_figures.csv, docs/evaluation/issue23/s19_offsupport4_fg02/world_figures.csv, docs/evaluation/issue23/s19_semantic_per_point_new_machine/world_figures.csv, docs/evaluation/issue23/s19_bundled_new_machine/world_figures.csv, docs/evaluation/issue23/s17_bundled/world_figures.csv, docs/evaluation/issue23/s17_mixed/world_figures.csv, docs/evaluation/issue23/s18_semantic_per_point/world_figures.csv, docs/evaluation/issue24/confidence/world_figures.csv, docs/evaluation/issue23/s16_continued/world_figures.csv, docs/evaluation/issue24/confidence30/world_figures.csv, docs/evaluation/issue24/ranked/world_figures.csv, docs/evaluation/issue23/wild_fg09_all/world_figures.csv, docs/evaluation/issue23/wild_fg05/world_figures.csv, docs/evaluation/issue23/wild_unit05/world_figures.csv, docs/evaluation/wild/world_figures.csv, docs/evaluation/issue23/wild23/world_figures.csv]
  labels:
    docs/evaluation/issue25/s36_precision_wild_val/world_figures.csv: "served since session 36 (bfloat16 on this CPU), in float32, and the antipodal baseline, session 35's machine's views (df0834a):"
    docs/evaluation/issue23/s34_wild/world_figures.csv: "served since session 33, session 32's views (session 34, a839323):"
    docs/evaluation/issue23/s32_wild_fix/world_figures.csv: "served since session 32 (the last pass filled; fills ranked by the least score above 0), session 32's views:"
    docs/evaluation/issue23/s32_wild/world_figures.csv: "session 32, the last pass filled alone (3d9bd24), with the antipodal baseline, the same views:"
    docs/evaluation/issue23/s29_wild/world_figures.csv: "session 29, in a copy of session 28's folder: the geometric fill (sscl_geometric_fill, served since) beside session 28's rows:"
    docs/evaluation/issue23/s28_wild/world_figures.csv: "served since session 28 (the sheet rank), this machine's views, with the planner without it and the antipodal baseline:"
    docs/evaluation/issue23/s27_wild_grouped/world_figures.csv: "served since 49a9a92 (distinct grasps tried group by group), session 26's views:"
    docs/evaluation/issue23/s27_wild_final/world_figures.csv: "served since session 27 (the crosswise fill, distinct grasps, the height rank), session 26's views, with its ablations and the peers:"
    docs/evaluation/issue24/s26_wild_crosswise/world_figures.csv: "session 26, the bundled weights, filled crosswise (off by default) beside the served planner, session 26's views:"
    docs/evaluation/issue25/s26_wild_grid/world_figures.csv: "candidate s26_grid_mix_1200 (session 26, normals from the image grid; not bundled), session 26's views (made again from the seeds):"
    docs/evaluation/issue25/s26_wild_kd/world_figures.csv: "its control s26_kd_1200 (the k-d tree's normals; not bundled), the same views:"
    docs/evaluation/issue25/s26_wild_bundled/world_figures.csv: "the bundled weights, the same views:"
    docs/evaluation/issue23/s22_wild_bundled/world_figures.csv: "bundled since session 22 (the midpoint), session 21's views, with the peers:"
    docs/evaluation/issue23/s21_wild_bundled/world_figures.csv: "bundled in sessions 17-21, the same views:"
    docs/evaluation/issue23/s21_wild_A/world_figures.csv: "candidate more_scenes_1200 (session 21, 957 scenes, threshold 0.7; not bundled):"
    docs/evaluation/issue23/s21_wild_B/world_figures.csv: "candidate more_scenes_lr1e4_1200 (session 21, peak lr 1e-4, threshold 0.9; not bundled):"
    docs/evaluation/issue23/s21_wild_mid/world_figures.csv: "the midpoint in session 21's run (bundled since session 22):"
    docs/evaluation/issue23/s20_offsupport4_plain_fg03/world_figures.csv: "candidate offsupport4_plain_1200 (session 20, the weighting alone, threshold 0.3; not bundled), session 19's views:"
    docs/evaluation/issue23/s19_offsupport4_fg03/world_figures.csv: "candidate offsupport4_1200 (session 19, the background off the support weighted 4, threshold 0.3; not bundled), session 19's views:"
    docs/evaluation/issue23/s19_offsupport4_fg02/world_figures.csv: "the same at threshold 0.2:"
    docs/evaluation/issue23/s19_semantic_per_point_new_machine/world_figures.csv: "control sem_per_point_1200 (threshold 0.3), session 19's views:"
    docs/evaluation/issue23/s19_bundled_new_machine/world_figures.csv: "bundled since session 17, session 19's views:"
    docs/evaluation/issue23/s17_bundled/world_figures.csv: "bundled since session 17 (foreground threshold 0.9), the same views:"
    docs/evaluation/issue23/s17_mixed/world_figures.csv: "candidate mixed_1400 (session 17, classic views mixed in; not bundled), the same views:"
    docs/evaluation/issue23/s18_semantic_per_point/world_figures.csv: "candidate sem_per_point_1200 (session 18, the semantic loss per point, threshold 0.3; not bundled), the same views:"
    docs/evaluation/issue24/confidence/world_figures.csv: "the weights bundled before (8215f8d), ranked with the instance's confidence ^ 10, the same views:"
    docs/evaluation/issue23/s16_continued/world_figures.csv: "the weights bundled since session 17 at threshold 0.95 (not kept), the same views:"
    docs/evaluation/issue24/confidence30/world_figures.csv: "the same at confidence ^ 30 (not kept):"
    docs/evaluation/issue24/ranked/world_figures.csv: "refined and ranked by the fit (session 13), the same views:"
    docs/evaluation/issue23/wild_fg09_all/world_figures.csv: "bundled, foreground threshold 0.9, unrefined (session 12's views):"
    docs/evaluation/issue23/wild_fg05/world_figures.csv: "bundled at threshold 0.5 (the same views):"
    docs/evaluation/issue23/wild_unit05/world_figures.csv: "bundled at threshold 0.5 (session 11's views):"
    docs/evaluation/wild/world_figures.csv: "bundled before (711096f):"
    docs/evaluation/issue23/wild23/world_figures.csv: "first candidate:"
  command: python -m model.evaluation.world_figures --out results/s29_wild_final --data data --splits wild --methods sscl,sscl_geometric_fill,geometric (commit 57b4aa4); python -m model.evaluation.world_figures --out results/s28_wild --data data --splits wild --methods sscl,sscl_no_sheet,sscl_no_guard,geometric (commit 5258980); python -m model.evaluation.world_figures --out results/s22_wild_mid_peers --data data --splits wild --methods sscl,sscl_no_guard,sscl_no_color,geometric,contact_graspnet --weights runs/mid_A05/sscl.safetensors (commit b5cf96d); python -m model.evaluation.world_figures --out results/s21_wild_<bundled | A | B | mid> --data data --splits wild --methods sscl,sscl_no_guard [--weights as in the AP rows] (commit d7d7c17); python -m model.evaluation.world_figures --out results/s20_wild_A --data data --splits wild --methods sscl,sscl_no_guard,geometric,contact_graspnet --weights runs/offsupport4_plain_1200/fg0.3.safetensors (commit 145c553); python -m model.evaluation.world_figures --out results/s19_wild_os4 --data data --splits wild --methods sscl --weights model/weights/candidates/offsupport4_1200/sscl.safetensors, the same on results/s19_wild_os4_fg02 with --weights runs/offsupport4_1200/fg0.2.safetensors, on results/s19_wild_spp with --weights model/weights/candidates/sem_per_point_1200/sscl.safetensors and on results/s19_wild with the bundled weights (commit 4afcfc0); python -m model.evaluation.world_figures --out results/s17_wild --data data --splits wild --methods sscl,sscl_no_guard,sscl_no_color (commit cb747f0); python -m model.evaluation.world_figures --out results/s17_mixed --data data --splits wild --methods sscl --weights runs/mixed_1400/card/sscl.safetensors (commit e40666f); python -m model.evaluation.world_figures --out results/s18_spp --data data --splits wild --methods sscl --weights runs/sem_per_point_1200/fg/fg0.3.safetensors (commit 8114cf6); python -m model.evaluation.world_figures --out results/s15_conf10 --data data --splits wild --methods sscl,sscl_no_color (commit a3449e0); python -m model.evaluation.world_figures --out results/s16_more --data data --splits wild --methods sscl,sscl_no_guard --weights model/weights/candidates/varied_more_1800/sscl.safetensors (commit 14dc294); python -m model.evaluation.world_figures --out results/s15_conf --data data --splits wild --methods sscl (power 30, commit 032718d); python -m model.evaluation.world_figures --out results/s13_sscl --data data --splits wild --methods sscl,sscl_no_color (commit 338a176); python -m model.evaluation.world_figures --out results/wild_fg09_all --data data --splits wild --methods sscl,sscl_no_color,geometric,contact_graspnet (commit 8215f8d); python -m model.evaluation.world_figures --out results/wild_fg0.5 --data data --splits wild --methods sscl --weights runs/fg_0.5.safetensors (commit 8215f8d); python -m model.evaluation.world_figures --out results/wild_unit05 --data data --splits wild --methods sscl,sscl_no_color --weights model/weights/candidates/varied_height_unit05/sscl.safetensors (bundled, commit fe2afc7); python -m model.evaluation.world_figures --out results/wild --data data --splits wild (bundled before, commit 5a5aacd); python -m model.evaluation.world_figures --out results/wild23 --data data --splits wild --methods sscl,sscl_no_color,geometric,contact_graspnet --weights model/weights/candidates/varied_height/sscl.safetensors (first candidate, commit f7aa03f)
  commit: f7aa03f
- kind: card
  title: The bundled weights' model card, held-out views of the varied world
  about: >-
    44 held-out views of `data/val_varied` (the varied world's validation scenes), at 20,000 and
    4,096 points (model/weights/MODEL_CARD.md has the weights' recipe). Angles in degrees, lengths
    in mm. *Nearest*: against the point's nearest candidate grasp (docs/DATA.md); otherwise against
    its primary grasp. The trivial predictor approaches along the camera ray, closes along the camera
    x axis made orthogonal to it, and opens to the training mean width; the normal rule approaches
    against the surface normal estimated from the cloud, closing by the same rule.
    Measured again in session 12 on the views regenerated on a new machine (close to, not identical
    with, the first card's: its trivial baselines move by up to 1 %), with the foreground figures:
    background labelled object and object recall at 0.5 and at the stored foreground threshold.
    Since session 22 the midpoint of session 16's continued run and its 957-scene continuation
    (docs/lab/2026-12-18-more-scenes-and-the-midpoint.md).
  files: [model/weights/validation.json]
  command: "git show ae55163:model/weights/sscl.safetensors > runs/init_ae55163.safetensors; python -m model.training.interpolate --start runs/init_ae55163.safetensors --end model/weights/candidates/more_scenes_1200/sscl.safetensors --alpha 0.5 --out runs/mid_s22/sscl.safetensors; python -m model.training.card --weights runs/mid_s22/sscl.safetensors --val data/val_varied --val-views 44 --foreground-threshold 0.9"
  commit: 18bc3c0
- kind: card
  title: "The weights bundled in sessions 17-21 (session 16's run continued, ae55163), the same views"
  about: >-
    The same 44 views of `data/val_varied`: the card of the weights at the midpoint's start
    (`git show ae55163:model/weights/validation.json`).
  files: [docs/evaluation/issue23/card_ae55163/validation.json]
  command: python -m model.training.card --run runs/varied_more_1800 --val data/val_varied --val-views 44 --foreground-threshold 0.9
  commit: cb747f0
- kind: card
  title: "Candidate s26_grid_mix_1200's model card (session 26: half the training views' normals from the image grid, served with them; not bundled), the same views"
  about: >-
    The same 44 views of `data/val_varied`, the normal features from the depth image's grid as the
    planner gives them to this network on RGB-D (model/weights/candidates/s26_grid_mix_1200/MODEL_CARD.md;
    docs/lab/2026-12-22-grid-normals-and-the-crosswise-fill.md).
  files: [model/weights/candidates/s26_grid_mix_1200/validation.json]
  command: python -m model.training.card --run runs/s26_grid_mix_1200 --val data/val_varied --val-views 44 --foreground-threshold 0.9 --out runs/s26_grid_mix_1200/card
  commit: 7f4844a
- kind: card
  title: "Its control s26_kd_1200's model card (session 26: the same run with the k-d tree's normals; not bundled), the same views"
  about: >-
    The same 44 views of `data/val_varied`; the weights are not committed (the lab entry above has the command that makes them).
  files: [docs/evaluation/issue25/s26_kd_card/validation.json]
  command: python -m model.training.card --run runs/s26_kd_1200 --val data/val_varied --val-views 44 --foreground-threshold 0.9 --out runs/s26_kd_1200/card
  commit: 7f4844a
- kind: card
  title: "Candidate mixed_1400's model card (session 17: classic-world views mixed in; not bundled), the same views"
  about: >-
    The same 44 views of `data/val_varied`; the candidate's weights are not committed (docs/lab/2026-12-17-the-run-continued.md has the command that makes them).
  files: [docs/evaluation/issue23/s17_mixed/validation.json]
  command: python -m model.training.card --run runs/mixed_1400 --val data/val_varied --val-views 44 --out runs/mixed_1400/card --foreground-threshold 0.9
  commit: e40666f
- kind: card
  title: "The weights bundled before (sessions 12-16, 8215f8d), the same views"
  about: >-
    The same 44 views of `data/val_varied`: the card of the weights that the continued run started from
    (`git show 8215f8d:model/weights/validation.json`).
  files: [docs/evaluation/issue23/card_8215f8d/validation.json]
  command: python -m model.training.card --run runs/varied_height_unit05_2700 --val data/val_varied --val-views 44, then python -m model.training.card --recalibrate model/weights/sscl.safetensors --val data/val_varied --val-views 44
  commit: fe2afc7, recalibrated at 8215f8d
- kind: card
  title: The first varied-world candidate's model card (height in metres; not bundled), the same views
  about: >-
    The same 44 views of `data/val_varied` (model/weights/candidates/varied_height/MODEL_CARD.md).
  files: [model/weights/candidates/varied_height/validation.json]
  command: python -m model.training.card --run runs/varied_height_2700 --val data/val_varied --val-views 44
  commit: f7aa03f
- kind: card
  title: The weights bundled before issue 23 (711096f), their card's views of the classic world
  about: >-
    78 held-out views of `data/seen` (new scenes, training objects; the classic world), at 20,000
    and 4,096 points: the card of those weights (`git show 711096f:model/weights/MODEL_CARD.md`).
  files: [docs/evaluation/cards/711096f_validation.json]
  command: python -m model.training.card --run runs/finetune_normals --val data/seen --val-views 78 --choice-radius-deg 20 --normal-prior 8 --refine-approach
  commit: 711096f
- kind: robot
  title: Simulated robot (clearing piles of novel objects)
  about: >-
    PyBullet, 10 scenes per object count, the same piles for every method; success = lifted and still
    held, completion = objects removed / objects placed (docs/EVALUATION.md). The arm rows drive the
    client's adapter on a simulated j2n6s300. The first rows are session 36's, on session 35's
    machine and session 33's piles: the planner served since then, its network in bfloat16 on this
    CPU (docs/lab/2026-12-25-bfloat16-and-fewer-points.md). Then session 35's, on its machine and
    session 33's piles: the served planner and the trial of the fit's contact patches inside the
    friction cone (sscl_friction_facing; not served), on the floating gripper beside the antipodal
    baseline, whose rows equal session 33's attempt for attempt, and on the arm (whose baseline is
    session 33's rows) (docs/lab/2026-12-25-the-friction-cone-and-the-lone-stone.md).
    Then session 33's, on session 30's
    machine, on piles of the 13 novel objects whose two thinner sides fit the 10 cm opening (the
    domino and the concave box, which no method lifted, left out; every earlier row holds all 15):
    the planner of session 32 and the baseline on the floating gripper and the arm, and the
    planner served since cd369d2 on both
    (docs/lab/2026-12-24-piles-the-gripper-fits.md). Then session 32's floating gripper, on
    session 30's machine: the served planner of 4763dd9 and the antipodal baseline
    (docs/lab/2026-12-24-the-last-pass-filled.md). Then session 31's, on session 30's
    machine and piles: the served planner re-checking with the KG-3 hand's boxes (options.collision_gripper
    kinova-kg3, as the Jaco2 client asks) and the adapter refusing a grasp within 2 cm of one that
    failed on the pile (the retry memory), beside the antipodal baseline with the same memory; then
    the hand's re-check without the memory, and the memory without it (8 piles, stopped)
    (docs/lab/2026-12-23-the-hands-own-re-check.md). Then session 30's: the served planner
    with the geometric fill on (c57ea19) and the antipodal baseline, both arm runs on session 30's
    machine (an AMD EPYC), beside session 28's floating rows, which were played on another machine
    (docs/lab/2026-12-23-the-fill-served-and-the-arm-again.md). Then session 28's: the served planner
    and the antipodal baseline, every row on one machine (docs/lab/2026-12-22-upright-sheets-and-the-robot-again.md).
    Then session 22's: the weights bundled
    since then, on the same piles as session 20's (each scene's placed objects the same), beside
    session 20's antipodal rows. Then session 20's: the weights bundled then
    and the antipodal baseline with today's planner, on that machine (the same pile seeds; on another
    processor the physics differs in its last digits, and so do the attempts). Then the weights bundled in session 17,
    on the same piles; then session 15's sscl with the
    instance's confidence in the rank, on the same piles as session 13's run on one machine:
    the bundled weights refined and ranked by the fit (the default since issue #24), and the
    antipodal baseline on the same piles (finished in session 14, the same command). Then session
    14's KG-3 rows on the same piles (tools.robot.arm_experiment; the hand alone with --hand-only;
    only finished scenes count, read the scenes column; docs/lab/2026-12-16-the-hand-alone.md).
    Then the bundled weights
    before the ranking, with and without the slide-only refinement; the older sscl rows are of
    the weights of each experiment's time: issue #7's for the floating gripper, cdfd308's for the arm.
  experiments:
    docs/evaluation/issue24/arm_s35/arm_attempts.csv: "Jaco2 arm, session 35, session 33's piles: the served planner (sscl, facing 0.5) and the friction cone (sscl_friction_facing: the rows the service played with facing 0.78 at ed768f5, renamed); the baseline is the geometric rows of arm_s33"
    docs/evaluation/issue24/float_s36/attempts.csv: "floating gripper, session 36, session 33's piles, session 35's machine: the planner served since session 36 (sscl: bfloat16 on this CPU)"
    docs/evaluation/issue24/arm_s36/arm_attempts.csv: "Jaco2 arm, session 36, session 33's piles, session 35's machine: the planner served since session 36 (sscl: bfloat16 on this CPU); the baseline is the geometric rows of arm_s33"
    docs/evaluation/issue24/float_s35/attempts.csv: "floating gripper, session 35, session 33's piles: the served planner (sscl), the trial of the friction cone (sscl_friction_facing, facing 0.78) and the antipodal baseline, one process each, side by side"
    docs/evaluation/issue24/float_s33/attempts.csv: "floating gripper, session 33, the piles of the 13 objects a 10 cm opening fits across: the served planner of 86a672a (as session 32's) and the antipodal baseline, one folder"
    docs/evaluation/issue24/float_s33_over/attempts.csv: "floating gripper, session 33: the planner served since cd369d2 (a jaw over a face counts at 0), the same piles"
    docs/evaluation/issue24/arm_s33_over/arm_attempts.csv: "Jaco2 arm, session 33: the planner served since cd369d2 (a jaw over a face counts at 0), the same piles (its baseline: the next file's geometric rows)"
    docs/evaluation/issue24/arm_s33/arm_attempts.csv: "Jaco2 arm, session 33, the same piles: the planner of 86a672a (with the hand's re-check and the retry memory, as session 31's) and the antipodal baseline with the memory"
    docs/evaluation/issue24/float_s32/attempts.csv: "floating gripper, session 32: the served planner of 4763dd9 (the last pass filled, fills in order) and the antipodal baseline, session 30's machine, both in one folder (the baseline's rows equal session 20's)"
    docs/evaluation/issue24/arm_s31/arm_attempts.csv: "Jaco2 arm, session 31: the served planner of 3684212 with the hand's re-check and the retry memory, and the antipodal baseline with the memory, session 30's machine and piles"
    docs/evaluation/issue24/arm_s31_hand_check/arm_attempts.csv: "Jaco2 arm, session 31: the hand's re-check alone (--no-retry-memory), the same piles"
    docs/evaluation/issue24/arm_s31_memory/arm_attempts.csv: "Jaco2 arm, session 31: the retry memory alone (--model-gripper-check; 8 piles, stopped), the same piles"
    docs/evaluation/issue24/arm_s30/arm_attempts.csv: "Jaco2 arm, session 30: the served planner of c57ea19 (the geometric fill on) and the antipodal baseline, both on this machine's piles"
    docs/evaluation/issue24/arm_s28/arm_attempts.csv: "Jaco2 arm, session 28: the served planner of d285621 (the crosswise fill, distinct grasps, the height rank) and the antipodal baseline, both on this machine's piles"
    docs/evaluation/issue24/float_s28/attempts.csv: "floating gripper, session 28: the same planner and the antipodal baseline, both on this machine's piles (one folder)"
    docs/evaluation/issue24/arm_s22/arm_attempts.csv: "Jaco2 arm, the weights bundled since session 22 (the midpoint) and today's planner; the antipodal rows are session 20's, on the same piles"
    docs/evaluation/issue24/float_s22/attempts.csv: "floating gripper, the weights bundled since session 22, session 22, the same piles (each scene's placed objects equal session 20's)"
    docs/evaluation/issue24/arm_s20/arm_attempts.csv: "Jaco2 arm, the weights bundled in sessions 17-21 and today's planner (refined, flat pads, the palm check), session 20, the same piles"
    docs/evaluation/issue24/float_s20/attempts.csv: "floating gripper, the weights bundled in sessions 17-21 and today's planner, session 20 (this machine's piles, both methods in one folder)"
    docs/evaluation/issue23/float_s17/attempts.csv: "floating gripper, the weights bundled in session 17 (the same piles)"
    docs/evaluation/issue24/float_confidence/attempts.csv: "floating gripper, the weights bundled before (8215f8d), ranked with the instance's confidence ^ 10 (session 15, the same piles)"
    docs/evaluation/issue24/float_ranked/attempts.csv: "floating gripper, refined and ranked (issue #24), session 13"
    docs/evaluation/issue24/kg3_pads/arm_attempts.csv: "KG-3 hand alone, flat pads (session 14, 4-5 scenes per count)"
    docs/evaluation/issue24/kg3_capsules/arm_attempts.csv: "KG-3 hand alone, the old capsule fingers (session 14, cut short)"
    docs/evaluation/issue24/arm_pads/arm_attempts.csv: "Jaco2 arm, flat pads and the palm check, refined sscl (session 14, cut short)"
    docs/evaluation/issue23/float_unit05/attempts.csv: floating gripper, the bundled weights (7f9e930)
    docs/evaluation/attempts.csv: floating gripper
    docs/evaluation/arm/arm_attempts.csv: Jaco2 arm
  files: [docs/evaluation/issue24/float_s36/attempts.csv, docs/evaluation/issue24/arm_s36/arm_attempts.csv, docs/evaluation/issue24/arm_s35/arm_attempts.csv, docs/evaluation/issue24/float_s35/attempts.csv, docs/evaluation/issue24/float_s33/attempts.csv, docs/evaluation/issue24/float_s33_over/attempts.csv, docs/evaluation/issue24/arm_s33_over/arm_attempts.csv, docs/evaluation/issue24/arm_s33/arm_attempts.csv, docs/evaluation/issue24/float_s32/attempts.csv, docs/evaluation/issue24/arm_s31/arm_attempts.csv, docs/evaluation/issue24/arm_s31_hand_check/arm_attempts.csv, docs/evaluation/issue24/arm_s31_memory/arm_attempts.csv, docs/evaluation/issue24/arm_s30/arm_attempts.csv, docs/evaluation/issue24/arm_s28/arm_attempts.csv, docs/evaluation/issue24/float_s28/attempts.csv, docs/evaluation/issue24/arm_s22/arm_attempts.csv, docs/evaluation/issue24/float_s22/attempts.csv, docs/evaluation/issue24/arm_s20/arm_attempts.csv, docs/evaluation/issue24/float_s20/attempts.csv, docs/evaluation/issue23/float_s17/attempts.csv, docs/evaluation/issue24/float_confidence/attempts.csv, docs/evaluation/issue24/float_ranked/attempts.csv, docs/evaluation/issue24/kg3_pads/arm_attempts.csv, docs/evaluation/issue24/kg3_capsules/arm_attempts.csv, docs/evaluation/issue24/arm_pads/arm_attempts.csv, docs/evaluation/issue23/float_unit05/attempts.csv, docs/evaluation/attempts.csv, docs/evaluation/arm/arm_attempts.csv]
  command: python -m model.evaluation --out results/s36_float_sscl --data data --stages simulation --methods sscl --sim-scenes 10 and python -m tools.robot.arm_experiment --out results/s36_arm --methods sscl --scenes 10 (commit df0834a); python -m tools.robot.arm_experiment --out results/s35_arm --methods sscl --scenes 10 (commit ed768f5, facing 0.78 served) beside --out results/s35_arm_wide --methods sscl --scenes 10 (in a worktree of b8c47e0, facing 0.5), concatenated; python -m model.evaluation --out results/s35_float_geometric --data data --stages simulation --methods geometric --sim-scenes 10 beside the same with --out results/s35_float_sscl --methods sscl and --out results/s35_float_facing --methods sscl_friction_facing (commit d14e6e4 for the last; its three attempts.csv concatenated); python -m model.evaluation --out results/s33_float --stages simulation --methods sscl --sim-scenes 10 beside --out results/s33_float --stages simulation --methods geometric --sim-scenes 10 (one folder, commit 86a672a), then --out results/s33_float_over --stages simulation --methods sscl --sim-scenes 10 (commit cd369d2); python -m tools.robot.arm_experiment --out results/s33_arm --methods sscl --scenes 10 beside --out results/s33_arm --methods geometric --scenes 10 (one folder, commit 86a672a; the two floating runs beside them), then --out results/s33_arm_over --methods sscl --scenes 10 (commit cd369d2, beside the AP run and the CI); python -m model.evaluation --out results/s32_float_fix --stages simulation --methods sscl --sim-scenes 10 (commit 4763dd9), beside --out results/s32_float --stages simulation --methods geometric --sim-scenes 10 (commit 3d9bd24; the baseline does not use the planner), their rows in one CSV; python -m tools.robot.arm_experiment --out results/s31_arm_sscl_kg3_memory --methods sscl --scenes 10 and --out results/s31_arm_geometric_memory --methods geometric --scenes 10 (side by side), their CSVs concatenated into results/s31_arm_same, then --out results/s31_arm_same --methods sscl,geometric --scenes 10 --floating docs/evaluation/issue24/float_s28/attempts.csv --report results/s31_arm_same/report.md (commit 3684212); --out results/s31_arm_sscl_kg3 --methods sscl --scenes 10 (3684212's tree before the memory, as --no-retry-memory gives today) and --out results/s31_arm_sscl_memory --methods sscl --scenes 10 --model-gripper-check (stopped after 8 piles); python -m tools.robot.arm_experiment --out results/s30_arm_sscl --methods sscl --scenes 10 and --out results/s30_arm_geometric --methods geometric --scenes 10 (side by side, one torch thread each), their CSVs concatenated into results/s30_arm_same, then --out results/s30_arm_same --methods sscl,geometric --scenes 10 --floating docs/evaluation/issue24/float_s28/attempts.csv --report results/s30_arm_same/report.md (commit c57ea19); python -m model.evaluation --out results/s28_float --stages simulation --methods sscl --sim-scenes 10, then --methods geometric into the same folder, and python -m tools.robot.arm_experiment --out results/s28_arm_same --methods sscl --scenes 10, then --methods geometric into the same folder, then --methods sscl,geometric --floating results/s28_float/attempts.csv --report results/s28_arm_same/report.md (commit d285621; the sscl arm rows were played in results/s28_arm and copied); python -m model.evaluation --out results/s22_float --stages simulation --methods sscl --sim-scenes 10 and python -m tools.robot.arm_experiment --out results/s22_arm --methods sscl,geometric --scenes 10 --minutes 70 --floating docs/evaluation/issue24/float_s20/attempts.csv --floating results/s22_float/attempts.csv --report results/s22_arm/report.md, its folder holding session 20's antipodal rows first (commit 39dd7de); python -m tools.robot.arm_experiment --out results/s20_arm --methods sscl,geometric --scenes 10 --minutes 75 (commit 92ffcbb; its first scenes at 5ea2a4a, the same planner); python -m model.evaluation --out results/s20_float --stages simulation --methods sscl --sim-scenes 10, then --methods geometric into the same folder (commit 92ffcbb); python -m model.evaluation --out results/s17_float --stages simulation --methods sscl --sim-scenes 10 (commit 879b8fa); python -m model.evaluation --out results/s15_float --stages simulation --methods sscl --sim-scenes 10 (commit a3449e0); python -m model.evaluation --out results/s13_float --stages simulation --methods sscl --sim-scenes 10, then --methods geometric into the same folder (commit 338a176; the geometric run finished at ed6e824, the simulation unchanged); python -m model.evaluation --out results/float_unit05 --stages simulation --methods sscl,sscl_refined --sim-scenes 10 (the bundled weights, commit 7f9e930); python -m model.evaluation --out results/eval --stages simulation --sim-scenes 10; python -m tools.robot.arm_experiment --out results/s14_kg3 --methods geometric,sscl --scenes 5 --hand-only and --out results/s14_arm --methods sscl,geometric --scenes 10 (commit 97aee24; the capsule rows by the same hand-only command at 734ee88); python -m tools.robot.arm_experiment --out results/arm10 --methods sscl,geometric --scenes 10 (commit 319205d)
  commit: df0834a, cd369d2, 86a672a, 4763dd9, 3d9bd24, 3684212, c57ea19, d285621, 39dd7de, 92ffcbb, 879b8fa, a3449e0, 338a176, 97aee24, 734ee88, 7f9e930 and 319205d
- kind: bench
  title: Speed with bfloat16 where the CPU has it (session 36, session 35's machine, an AMD EPYC with AVX-512 BF16)
  about: >-
    The same benchmark and protocol (nothing else running) at commit df0834a, with the network's
    shared MLPs in bfloat16 (precision auto on this CPU) and the float32 pipeline interleaved on the
    same frames (--compare-precision float32). The issue's reference code (bc870e7, `python -m
    model.pipeline.bench --runs 5` in a worktree) read 410.2 ms before this run and 343.4 ms after
    it for the 640 x 480 total: this run's 221.7 ms is 0.54-0.65x of it (issue #25 asks 0.6x). At
    1280 x 720 the in-process wall is 200.8 ms (asks 250), the client's wall through HTTP 293.2 ms
    as JSON and 272.3 ms as multipart (asks 300), and the service peaks at 645 MB (asks 1 GB).
    Contact-GraspNet's CPU port is 8.2x slower at 1280 x 720 (asks 8x) and 6.8x at 640 x 480. The
    float32 wall is 1.19-1.21x the bfloat16 one. This machine drifts by 15-20 % within minutes: an
    earlier run of the same commit read 0.47-0.48x of the reference at 640 x 480 and 8.9x against
    Contact-GraspNet, but 374-398 ms through HTTP (docs/lab/2026-12-25-bfloat16-and-fewer-points.md).
  files: [docs/evaluation/bench/pipeline_s36.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --compare-precision float32 --out results/s36_bench_final.json
  commit: df0834a
- kind: bench
  title: Speed of the planner served since session 33 (session 35's machine, an AMD EPYC)
  about: >-
    The same benchmark and protocol (nothing else running) at commit c72e096, on session 35's
    machine: an AMD EPYC with AVX2, 2 cores, much faster on this workload than session 30's. The
    issue's reference code (bc870e7, `python -m model.pipeline.bench --runs 5` in a worktree) read
    316.6 ms before this run and 306.2 ms after it for the 640 x 480 total: this commit's 238.7 ms
    is 0.75-0.78x of it (issue #25 asks 0.6x). At 1280 x 720 the in-process wall is 244.2 ms (asks
    250), the client's wall through HTTP 291.7 ms as JSON and 295.0 ms as multipart (asks 300), and
    the service peaks at 626 MB (asks 1 GB). Contact-GraspNet's CPU port is 7.7x slower at 640 x
    480 and 6.3x at 1280 x 720 (asks 8x). The refinement adds 7.5 and -3.5 ms to the median total
    (issue #24 asks at most 40).
  files: [docs/evaluation/bench/pipeline_s35.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/s35_bench.json
  commit: c72e096
- kind: bench
  title: Speed with the geometric fill on and the first layers before the gather (session 30's machine, an AMD EPYC)
  about: >-
    The same benchmark and protocol (nothing else running: the arm experiment stopped with SIGSTOP)
    at commit ee5441c, on session 30's machine: an AMD EPYC at 2.0 GHz with AVX2, 2 cores, far
    slower on this workload than sessions 24 and 27's AMD machines and session 28's Intel one. The
    issue's reference code (bc870e7, `python -m model.pipeline.bench --runs 5` in a worktree) read
    954 ms before this run and 1038 ms after it for the 640 x 480 total: this commit's 665 ms is
    0.64-0.70x of it. Contact-GraspNet's CPU port is 5.7x slower at 640 x 480 and 6.1x at 1280 x
    720 (600 ms in-process wall); through HTTP at 1280 x 720 the client's wall is 750-754 ms; the
    service peaks at 706 MB. The sample's views are not short of grasps, so the geometric fill
    does not run on them. The forward's own change (PointMLP.split_first) is measured
    interleaved in one process instead (`python -m tools.bench.forward_against c57ea19 --runs
    10`; docs/lab/2026-12-16-inference-speed.md, session 30): the machine's drift between whole
    benchmark runs is larger than it.
  files: [docs/evaluation/bench/pipeline_s30.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s30.json
  commit: ee5441c
- kind: bench
  title: Speed with the sheet rank (session 28's machine, an Intel Xeon)
  about: >-
    The same benchmark and protocol (nothing else running) at commit a7986f2, on session 28's
    machine: an Intel Xeon at 2.60 GHz with AVX-512, 2 cores, slower on this workload than the AMD
    machines before it. The issue's reference code (bc870e7, `python -m model.pipeline.bench
    --runs 5` in a worktree) read 588.6 ms before this run and 593.4 ms after it for the 640 x
    480 total: this commit's 400.0 ms is 0.67-0.68x of it. Contact-GraspNet's CPU port is 4.2x
    slower at 640 x 480 and 5.6x at 1280 x 720 (375 ms in-process wall); through HTTP at 1280 x
    720 the client's wall is 469-499 ms; the service peaks at 769 MB.
  files: [docs/evaluation/bench/pipeline_s28.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s28.json
  commit: a7986f2
- kind: bench
  title: Speed with distinct grasps tried group by group (session 27's machine)
  about: >-
    The same benchmark and protocol (nothing else running), after the next table's commit: the
    re-check loop now tries the best candidate of each 3 cm group first and the rest after them
    as stand-ins, so that 50 distinct grasps pass in fewer chunks (refine 42 -> 20 ms and recheck
    32 -> 22 ms at 640 x 480 against the next table; the validation AP moved -0.07 +- 0.05 on
    val_varied and +0.04 +- 0.05 on val_classic, paired, fast scorer). The other stages read
    slower than an hour before on the same code (prepare 92 against 84 ms, forward 172 against
    159 ms): this machine's noise between runs. The issue's reference code (bc870e7, `python -m
    model.pipeline.bench --runs 5`) read 603 ms before this run and 448 ms after it for the 640 x
    480 total: this commit's 350 ms is 0.58-0.78x of it.
  files: [docs/evaluation/bench/pipeline_s27c.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s27c.json
  commit: 49a9a92
- kind: bench
  title: Speed with distinct grasps and the height rank (session 27's machine)
  about: >-
    The same benchmark and protocol (nothing else running), at commit fa2ce79: the crosswise
    fill, the distinct grasps (a 3 cm pose-NMS after the fit and the re-check) and the height rank
    on by default. The distinct grasps cost time: to return 50 grasps 3 cm apart the re-check loop
    fits and checks a second or third chunk of 100 candidates on most views (refine 18 -> 42 ms,
    recheck 14 -> 32 ms at 640 x 480 against the next table, c5f7632, the same machine an hour
    earlier). A filter that skipped candidates by an already kept grasp before their fit left the
    refine stage's median where it was (41.6 against 40.0 ms, /tmp script of the session) and was
    not kept. The issue's reference code (bc870e7, `python -m model.pipeline.bench --runs 5`) read
    474 ms before this run and 578 ms after it for the 640 x 480 total: this commit's 343 ms is
    0.59-0.72x of it.
  files: [docs/evaluation/bench/pipeline_s27b.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s27b.json
  commit: fa2ce79
- kind: bench
  title: Speed with the crosswise fill on by default (session 27's machine)
  about: >-
    The same benchmark and protocol (nothing else running), the weights bundled since session 22,
    at commit c5f7632, the crosswise fill on (it did not run: every benchmark view gives 50
    grasps of the network's own). Session 26's and 27's machine (AMD EPYC, 2 cores) is slower than
    session 24's: the issue's reference code (bc870e7, `python -m model.pipeline.bench --runs 5`
    in a worktree of it) read 526 ms before this run and 584 ms after it for the 640 x 480 total
    (session 24's machine: 363 and 283), so the 640 x 480 total is 0.49-0.54x of it here.
  files: [docs/evaluation/bench/pipeline_s27.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s27.json
  commit: c5f7632
- kind: bench
  title: Speed after session 23's changes (session 24's machine)
  about: >-
    The same benchmark and protocol (nothing else running; a new machine of the same kind, AMD
    EPYC, 2 cores), the weights bundled since session 22, at commit 7492e95: the freed heap kept
    for the next request, the colour decoded beside the depth, the back-projection in place
    (docs/lab/2026-12-16-inference-speed.md, "Session 23"). Its Contact-GraspNet row is not
    the port as it runs on its own: session 23 made the benchmark keep its freed heap as the
    service does, for the whole process, and the port, timed in that process, ran 1.5-2.2x
    faster for it (992-1380 against 2113-2300 ms a frame, the same session). Its ratios
    (4.4x and 3.7x) are therefore too low; the benchmark now times the port in a fresh process.
    Four more runs of the same session without HTTP, the
    commit before session 23 (f3b705e) interleaved with this one, read 241-283 ms (this commit)
    and 240-296 ms (f3b705e) for the 1280 x 720 wall, and the issue's reference code (bc870e7,
    `python -m model.pipeline.bench --runs 5`) 363 and 283 ms for the 640 x 480 total, before and
    after.
  files: [docs/evaluation/bench/pipeline_s24.json]
  command: python -m tools.bench.pipeline --runs 5 --http --reference --unrefined --out results/bench_s24.json
  commit: 7492e95
- kind: bench
  title: Speed with the weights bundled since session 22 (session 22's machine)
  about: >-
    The same benchmark and protocol as the next table (nothing else running), on session 22's
    machine (AMD EPYC, 2 cores), the midpoint weights as served, with the pipeline without the
    refinement interleaved on the same frames (the refinement adds 10.3 ms to the 640 x 480
    median total and 7.7 ms to the 1280 x 720 one; its own stage 15-17 ms), and the client's
    encoding of each frame timed apart from its request (`client encode`: PNG at zlib level 1
    since this session, docs/INFERENCE.md). An earlier run of the same session, before the
    encoding change and without its rows, read 341 ms for the 1280 x 720 wall (here 315) and
    469-526 ms client wall through HTTP (here 394-404): read the figures as ratios within one run.
  files: [docs/evaluation/bench/pipeline_s22.json]
  command: python -m tools.bench.pipeline --http --reference --unrefined --runs 3 --out results/bench_s22b.json
  commit: 6cf9d70
- kind: bench
  title: Speed, RGB-D frame to grasps
  about: >-
    The bundled weights (session 17's) at their operating point, as served (refinement on), on the
    committed 640 x 480 sample (3 views) and the two 1280 x 720 views, 20,000 points, 2 threads, with
    nothing else running (session 17, after training and evaluation had ended): each stage
    in-process (`observation` is the back-projection of the frame; `wall` is it and the plan, as
    Contact-GraspNet's figure includes its own), then POST /grasps through the service as deployed,
    `python -m service` in a process of its own, on loopback (JSON and multipart; client wall and
    the server's own total), Contact-GraspNet's CPU port on the same frames, and clustering + NMS the
    paper's way (scikit-learn MeanShift, the loop pose-NMS) on the same network outputs. Peak RSS:
    the benchmark's process (Contact-GraspNet inside it) and the service's own process, which served
    every frame above. The code before issue 25 (bc870e7) timed against ours in one session, for the
    issue's 0.6x ratio: docs/lab/2026-12-16-inference-speed.md.
  files: [docs/evaluation/bench/pipeline.json]
  command: python -m tools.bench.pipeline --http --reference --runs 3 --out docs/evaluation/bench/pipeline.json
  commit: 575e400
- kind: bench
  title: Speed on another machine (session 19)
  about: >-
    The same benchmark on session 19's machine (AMD EPYC, Zen 2, AVX2 without AVX-512, where the run
    above was on an Intel Xeon with AVX-512), the same weights, frames and protocol, with
    training and data generation stopped (SIGSTOP) for the run, and the pipeline without the
    refinement interleaved on the same frames (`total, unrefined`, `wall, unrefined`): the
    refinement adds 13.2 ms to the 640 x 480 median total and 1.6 ms to the 1280 x 720 one (issue
    #24 allows 40; its own stage median is 22 and 28 ms, the rest is the two runs' noise). A first quiet run on the same machine an hour earlier read 454 against 517 ms
    for the 1280 x 720 wall: read these figures as ratios within one run.
  files: [docs/evaluation/bench/pipeline_s19.json]
  command: python -m tools.bench.pipeline --http --reference --unrefined --runs 3 --out docs/evaluation/bench/pipeline_s19.json
  commit: 4afcfc0
- kind: service
  title: The service's worst cases and its container
  about: >-
    The weights bundled before issue 23's (711096f's). CPU time, wall time and peak memory of one request, the largest the service accepts beside a
    typical one: the sample view; a committed 1280 x 720 frame; RGB-D at the pixel budget (3840 x 2160, 50,000 points, up to 1,000
    grasps; a synthetic wavy surface with noise colour and no object, on which the network finds
    next to nothing to grasp); a cloud at the point budget. Size a container for
    SSCL_WORKERS x (peak - before) above the idle process (docs/SERVICE.md). Then the image built and
    started by `make image-test` (podman).
  files: [docs/evaluation/bench/worst_case.json, docs/evaluation/bench/image.json]
  command: python -m tools.bench.worst_case --runs 3 --out docs/evaluation/bench/worst_case.json; IMAGE_TEST_REPORT=$PWD/docs/evaluation/bench/image.json make image-test
  commit: "08d5956 (the image: 497f449)"
