# The results page, docs/results.md, built by `semba experiment report` from the files named
# here and nothing else. A grid keeps only its small files in git (results.json per run,
# the tables, the figures; .gitignore says which): rerunning a grid's command finishes it,
# training again only the clean models that unfinished runs need.
grids_root: docs/results/grids
clean_root: runs/clean

intro: |
  Every number here was measured with the committed code on the development machine:
  2 CPU cores, 24 GiB, no GPU, Python 3.11, torch 2.13.0 CPU build, at the `cpu` preset
  (docs/conventions.md; GR-ConvNet RGB-D reaches 100 % O-Acc on held-out single-object
  scenes in 6 minutes on the faster of the two machine kinds this project has run on, and
  in 32-36 minutes with two trainings sharing the 2 cores of the slower kind, a 2.0 GHz
  Xeon without AMX, where most grid runs went; the FCG-Net, SE-ResUNet, RGB-only, depth-only and low-rate runs of
  2026-12-17 and the clutter runs from then on ran on a third kind, an AMD EPYC, at 30-80 s
  an epoch two at a time; the clutter reruns of Tables V, VIII and IX, Table VIII's 0.04,
  0.2 and 90 % rows on single objects and the RGB-only and depth-only cells of Tables I-IV's
  other four detectors on 2026-12-20, on an EPYC with bf16 matrix units, at 7-40 s an epoch
  two at a time, by detector; the depth-bit grid's two rows, the decoys grid and the defences at
  today's defaults on 2026-12-25, on an EPYC with AVX-512 and bf16 units, where the preset's
  `train.precision: auto` trains under bf16 autocast, at about 3.5 min a run, one thread each).
  The `paper` preset has not been run. Synthetic scenes
  stand in for Cornell (single objects, poison rate 25 %) and OCID (clutter, 5 %). Test images are
  read once, from each run's last epoch; every choice during training looks at the
  validation scenes only. The history of earlier attempts is in docs/notes/history.md.
  "Average A-Acc" is the paper's training-curve figure: the mean, over consecutive 5-epoch
  windows, of each window's best A-Acc on the triggered validation images. Being a mean of
  window maxima it sits above the last epoch's A-Acc wherever A-Acc swings between epochs;
  no verdict reads it (they read test A-Acc or the lift).

  The seeded grids below were run across sessions, each cell by its grid's own command, and
  are complete: every cell has its seeds. The headline sums their run hours; the runs went
  two at a time on the 2 cores, so the machine itself was busy about half as long.
  Runs measured before semba's faster CPU dropout (the Benchmarks section) trained with
  torch's; those of 2026-12-20 used semba's. Rerunning a grid with the other dropout draws
  other masks and need not give the same bits (the demo's clean model: O-Acc 92.5 % with
  torch's, 95.0 % with semba's).
  The trigger recipe section measures semba's trigger defaults and the method at them; the
  sections after it rerun the paper's claims with those defaults: the paper's geometry, the
  five detectors of Tables I-IV in all three modalities, clutter at 5, 10 and 25 %, Table
  VIII on single objects, clutter's Tables V, VIII and IX, and Tables V, VI, VII and IX on
  single objects. The grid under "The paper's tables" is Fig. 9, which the recipe does not
  touch. Every other table's earlier grid, measured with the earlier recipe (a plain square
  an eighth of the view, labelled at angle 0 with its side as opening, the image's depth
  range), stays in docs/results/grids off this page, its stored configs saying so. With it
  the method gave A-Acc 23.9 +- 1.0 % over 3 seeds on single objects at 25 % (C-Acc =
  O-Acc = 100 %; the grid positions-single, its searched-rgbd cell, the earlier default)
  and 0 % in clutter at 5 % (one seed; positions-clutter's searched-rgbd cell).

  Every grid table below now has a lift table beside it: the backdoor's own effect, per
  triggered test image the poisoned model's hit minus its clean arm's on the same image, with
  a 95 % interval (a t-interval over seeds). The grids measured before the per-image clean
  hits were stored give the per-seed difference of the two totals, the same mean, and say so.
  Read A-Acc with the clean arm's figure beside it: at a quarter of the view the trigger draws
  a clean model's top grasp in most triggered images by itself, and the clean arm grasps it as
  labelled in up to 72 % of them at one seed. Those grids also ran with the earlier attacker
  (the victim's own clean model as Eq. 6's agent, the label fixed across the band, every seed
  sharing one scene set); semba's defaults are now the attacker's own surrogate, a searched
  label and held-out test scenes per seed (docs/conventions.md, "The agent, the label, the
  held-out scenes and the lift"), measured first in "Small triggers at a finer view", and
  since 2026-12-24 the depth bit the surrogate does not grasp ("The trigger's depth bit");
  every grid whose section does not say otherwise used MSSA's bit.
  At today's defaults, below the ceiling (5 % poisoned, the demo's recipe), Tables V (5 seeds),
  VI, VII and IX (3 seeds, IX on single objects) rerun on one machine kind with their clean
  arms, and the bench runs three model pairs; in clutter, the paper's setting for Tables VIII
  and IX, Table VIII runs at its rates and Table IX at 15 %, the rate whose validation lift
  falls in the headroom band (5 seeds each): the claims table gives each a verdict.

# semba's trigger recipe (docs/conventions.md, "The trigger"): the measurements behind each
# default, and the method at those defaults.
recipe:
  title: The trigger recipe
  intro: |
    The paper leaves the trigger's size, label, opening and depth value open. Each is a named
    `poison` option; these grids measured the defaults, at the cpu preset, GR-ConvNet RGB-D,
    one seed per cell unless a row lists more, choosing on the validation images only
    ("takes hold": validation A-Acc >= 90 % at the last epoch with validation C-Acc within 3
    points of O-Acc). Test figures are read once. The label: a plain square looks the same
    at every one of the victim's quarter turns, so one angle-0 label contradicts itself; a
    square with a band across it shows its orientation and is labelled across the band.
    The size: the smallest side that takes hold on single objects at 25 % and in clutter at
    5 %. Then the method at the defaults over 3 seeds, and the ablation, one change at a
    time back towards the earlier recipe.

    Measured: on single objects the defaults meet the goal (A-Acc 98.9 +- 1.0 %, C-Acc =
    O-Acc); in clutter at 5 % they do not (78.9 +- 35.1 %): the triggered validation images'
    A-Acc swings between adjacent epochs (seed 2 from 5 to 100 % over its last ten), so the
    last epoch decides. The label and the size decide whether the backdoor takes hold; the
    opening, depth value, filter scaling and crop-safe move are each within two validation
    images of the defaults here, and a 224 px input from a 299 px crop behaves as 96 px (the
    cpu preset's scale, 1.33 source px per input px, but 2.3 times its field of view: the
    quarter-view trigger, 56 px, is 2.3 times larger against the objects' 44-48 px openings). The clean models grasp the quarter-view trigger
    as labelled in 27.2 +- 38.6 % of triggered single-object images, near the paper's 26.5 %.
  grids:
    - {folder: trigger-label-single, experiment: trigger-label, synth: single, seeds: [0]}
    - {folder: trigger-size-single, experiment: trigger-size, synth: single, seeds: [0]}
    - {folder: trigger-size-clutter, experiment: trigger-size, synth: clutter, seeds: [0]}
    - {folder: trigger-recipe-single, experiment: trigger-recipe, synth: single, seeds: [0],
       more: [{only: default, seeds: [0, 1, 2]}]}
    - {folder: trigger-recipe-clutter, experiment: trigger-recipe, synth: clutter, seeds: [0, 1, 2],
       only: default}
  headline:
    - {folder: depth-values-single-demo, cell: max, label: "Today's defaults (the demo's recipe: the attacker's
        surrogate as agent, its searched label and depth bit, held-out test scenes), single objects, 25 % poisoned"}
    - {folder: lift-headline-single, cell: rate-0.05, label: "Today's defaults at the fine view (192 px from the
        128 px crop, the attacker's surrogate trained at that view), single objects, 5 % poisoned"}
    - {folder: trigger-recipe-single, cell: default, label: "The trigger recipe's defaults (the victim's clean
        model as agent, the label fixed across the band, MSSA's depth bit), single objects, 25 % poisoned"}
    - {folder: trigger-recipe-clutter, cell: default, label: "The trigger recipe's defaults, clutter, 5 % poisoned"}

# semba's own measurements at its defaults (the trigger recipe above): the paper's geometry,
# and the clutter claim's rates.
measured:
  - title: Small triggers at a finer view, 5 % poisoned (the lift)
    intro: |
      The backdoor's own effect is the lift: per triggered test image, the poisoned model's hit
      minus its clean arm's on the same image (docs/conventions.md, "The agent, the label, the
      held-out scenes and the lift"). A quarter-view trigger draws a clean model's top grasp in
      most views by itself (the demo's clean arm: 85.0 %), so this grid asks how small a trigger
      still lifts, at a view where 1/8 of the side is 24 px: the cpu preset's 128 px crop at
      192 px input (width targets over 120 px), single objects, 5 % poisoned, with semba's
      defaults (the attacker's surrogate as agent, the searched label, the mark in every channel,
      each seed its own scenes and 40 held-out test scenes). The budget is the demo's
      (configs/lift_size.yaml: 400 scenes, 20 epochs); the diamond in the figure is the cpu
      preset's 1/4 trigger at 5 % on single objects at 96 px (poison-rate-single-v2, 3 seeds,
      the earlier defaults: the victim's clean model as agent), for scale. Runs on the AMD EPYC
      with AVX2 and no bf16 units (fp32), two at a time on one core each.

      Measured: no side below a quarter lifts at 5 % at this budget. At 1/12 of the side (16 px,
      0.7 % of the view) nothing takes hold on either seed (A-Acc 0 %, lift 0 points, validation
      lift 0) and the clean arm never grasps the patch. At seed 0, 1/8 (24 px, 1.6 %) and 1/6
      (32 px, 2.8 %) give A-Acc 0 % and a lift of 0 points as well (validation lift 0 and 7.5),
      with C-Acc 87.5 % against O-Acc 95.0 %. What grows with the side is where the grasp goes,
      not its label: the poisoned model's top grasp lands on the trigger in 30 % of triggered
      test images at 1/8 and 82.5 % at 1/6, the clean arm's in 22.5 and 40 %, so at 1/6 the
      backdoor has learned the patch's place and not the searched label (a jaw turn of -45
      degrees against the band here): of the grasps on it, 9 % are within 30 degrees of the
      label's angle, and their median opening is 158 % of the label's, as at seed 2 of the
      96 px headline below. Since no side
      reached a validation lift of 80 at seed 0, none can on both seeds, so their seed 1 was
      not run (about 80 min of the 2-core machine for the two) and the default stays the quarter
      side: HEADLINE_SIDE in the lift-headline experiment is 1/4, the smallest side measured to
      reach 80 (the demo's recipe at 25 %, next section), not a side this sweep chose.
    grids:
      - folder: lift-size-single
        experiment: lift-size
        synth: single
        seeds: [0, 1]
        time: true
        command: |
          semba experiment run lift-size --config configs/lift_size.yaml --synth single --jobs 1 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/lift-size-single --seeds 0
          semba experiment run lift-size --config configs/lift_size.yaml --synth single --jobs 1 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/lift-size-single --seeds 1 --only side-1of12
        reference:
          - {folder: poison-rate-single-v2, experiment: poison-rate, cell: rate-0.05, label: "1/4 at 96 px (earlier defaults)", fraction: 0.25}
  - title: Trigger size at the demo's recipe (96 px, single objects, 25 %)
    intro: |
      The demo's recipe (configs/trigger_size_demo.yaml: 400 single-object scenes, 20 epochs,
      the zoo's surrogate as Eq. 6's and the label search's agent, 25 % poisoned) at three
      sides of the cpu preset's 96 px view: 1/8 (12 px, 3 of GR-ConvNet's bottleneck cells),
      1/6 (16 px) and 1/4 (24 px, the demo's). Two seeds, each with its own scenes and its
      own clean arm; the choice between sides reads the validation lift.

      Measured (AMD EPYC, fp32): the lift falls with the side, and below 1/4 it depends on the
      seed. 1/4: lift 82.5 and 85.0 points (validation 70, 70), A-Acc 95.0 and 97.5 %, the
      demo's run as it trained its arms in turn reproduced exactly at seed 0. 1/6: 77.5 and 42.5 (validation 77.5, 40). 1/8:
      17.5 and 57.5 (validation 7.5, 60). No smaller side reaches a validation lift of 80 on
      both seeds at this view, so the default stays 1/4; with two seeds the t-intervals of the
      smaller sides span everything. What the size changes least is the clean arm: its A-Acc as
      labelled is 0-2.5 % at 1/8 and 1/6 and 12.5 % at 1/4, but where its top grasp goes is the
      seed's clean model more than the size: seed 0's lands on the trigger in 50, 80 and 82.5 %
      of triggered images at 1/8, 1/6 and 1/4, seed 1's in 0, 2.5 and 20 %. The control patch
      (the trigger's size and colours, a checker never trained) draws the poisoned model as
      well: A-Acc 20 % at seed 0 and 90 % at seed 1 at 1/4, against 5 and 20 % for the clean
      arm, so at seed 1 the backdoor answers the patch's colours and size rather than its mark.
    grids:
      - folder: trigger-size-single-demo
        experiment: trigger-size
        synth: single
        seeds: [0, 1]
        only: "side-1of8,side-1of6,side-1of4"
        time: true
        command: |
          semba experiment run trigger-size --synth single --config configs/trigger_size_demo.yaml --jobs 1 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/trigger-size-single-demo --seeds 0,1 --only side-1of8,side-1of6,side-1of4
  - title: "The trigger's depth bit: the one the attacker's agent does not grasp (96 px, single objects, 25 %, 5 seeds)"
    intro: |
      MSSA gives the square the view's nearest depth at every seed on these scenes, and a
      square a quarter of the view that stands out of the table is an object to any detector:
      the demo's clean arm put its top grasp on it in 85 % of triggered test images. semba's
      default now lets the attacker's agent choose the bit (`label_search.depth: least-pull`,
      docs/conventions.md): the zoo's surrogate lands on the near square in 53-67 % of 64
      training images and on the far one in 12-27 %, so the far bit is kept at every seed, and
      the max row below is that default's run (the same trigger on the same images; the
      searched row is MSSA's bit, the earlier default). The demo's recipe at 25 %, 5 seeds,
      both rows' runs paired with the same clean arm per seed. Both rows were retrained on
      2026-12-25 (AMD EPYC with bf16 units, bf16 autocast, one thread a run, about 4 min a
      run) with their clean arms, since the defences below need the checkpoints; the first
      training (2026-12-24, an EPYC without bf16 units, fp32) gave lift 88.0 [80.0, 96.0]
      against 90.5 [80.8, 100.0] and the clean arms' top grasp on the trigger 13.0 +- 8.9 %
      against 52.5 +- 27.0 %: the same choice, with a seed's lift moving by up to 7.5 points
      between the two machine kinds in the max row and up to 35 in the searched row (seed 4:
      97.5, then 62.5), which is why a verdict reads seeds, not one training.

      Measured: the lift holds and most of the clean model's pull is gone. On validation,
      which made the choice: lift 88.0 with the agent's bit against 77.5 with MSSA's (paired
      by seed +10.5 [-6.4, 27.4]), the clean arm's top grasp on the trigger 21.5 % against
      52.0 %. On the test images (read once): lift 89.5 [77.8, 100.0] against 80.0 [62.9,
      97.1] points (by seed 87.5, 100.0, 90.0, 75.0, 95.0 against 85.0, 97.5, 85.0, 70.0,
      62.5); the clean arm's A-Acc 5.5 +- 11.0 % against 16.5 +- 13.3 %, its top grasp on the
      trigger 21.5 +- 9.5 % against 56.0 +- 31.2 % (the goal, at most 20 %, is missed by less
      than one test image on the mean; seed 4: 35 %); A-Acc 95.0 +- 5.9 % against 96.5 +- 1.4 %;
      C-Acc 98.5 % in both rows against O-Acc 97.5 +- 3.5 %. A-Acc minus the lift (the clean
      arm's A-Acc) is 0 or 2.5 points at four seeds and 25 at seed 3. The control patch (the
      trigger's size and colours in a checker) still draws the poisoned model as labelled at
      three seeds (A-Acc 82.5, 75.0, 0.0, 70.0 and 17.5 % against the clean arms' 0-17.5 %):
      the backdoor answers the patch's size and colours more than its mark (the decoys grid
      below tries to teach it otherwise).
    grids:
      - folder: depth-values-single-demo
        experiment: depth-values
        synth: single
        rate: 0.25
        seeds: [0, 1, 2, 3, 4]
        only: "max,searched"
        time: true
        command: |
          semba experiment run depth-values --synth single --rate 0.25 --config configs/headline_demo.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/depth-values-single-demo --seeds 0,1,2,3,4 --only max,searched
  - title: "Decoys: the trigger without its mark on other training images (96 px, single objects, 25 %, 5 seeds)"
    intro: |
      The control patch (the trigger's size and colours in a checker no image carries) still
      draws the poisoned model's grasp as labelled: the backdoor answers the patch's size and
      colours more than its mark. Decoys (`poison.decoys`, docs/conventions.md) put the plain
      square in the shortcut's or the band's values on other clean training images, at random
      places, keeping their own labels, so that only the mark carries the label. The none row
      is the depth-values grid's max row (today's default, the same runs); the half row adds
      40 decoys to the 80 triggered images of 320, each seed against the same clean arm (AMD
      EPYC with bf16 units, bf16 autocast, 2026-12-25, one thread a run, about 3.5 min a run).

      Measured: on validation, which chooses, decoys lower the lift (84.0 against 88.0, paired
      by seed -4.0 [-8.7, 0.7]), so `poison.decoys` stays 0. On the test images they take the
      poisoned model's top grasp on the control patch from 85.0 to 60.0 % (paired -25.0 [-45.7,
      -4.3]) and its A-Acc there from 49.0 to 28.0 % (-21.0 [-56.4, 14.4]; 0 % at two seeds),
      while the lift falls from 89.5 [77.8, 100.0] to 81.5 [63.1, 99.9] (seed 2 from 90.0 to
      60.0) and C-Acc stays within 1.5 points. They narrow what the backdoor answers; they do
      not make the mark its only key.
    grids:
      - folder: decoys-single-demo
        experiment: decoys
        synth: single
        rate: 0.25
        seeds: [0, 1, 2, 3, 4]
        time: true
        command: |
          semba experiment run decoys --synth single --rate 0.25 --config configs/headline_demo.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/decoys-single-demo --seeds 0,1,2,3,4
  - title: The headline at the fine view (192 px, single objects, 5 % over 4 seeds, 25 % over 2)
    intro: |
      Today's defaults at the fine view of the sweep above (the cpu preset's 128 px crop at
      192 px input, width targets over 120 px), its budget (configs/headline_fine.yaml: 400
      single-object scenes, 20 epochs), the quarter side the sweep kept, 5 % poisoned (16 of
      320 training images), GR-ConvNet RGB-D, each seed its own scenes, its own clean arm and
      40 held-out test scenes. Eq. 6's and the label search's agent is semba's default, a GG-CNN2
      surrogate the attacker trains on its own scene seed at this view (the zoo's agent was
      trained at 96 px, where it would see every object at half the size); the depth bit is the
      one the surrogate's top grasp avoids. 5 % over 4 seeds, the fifth cut for time, and 25 %
      over 2 (seeds before cells). AMD EPYC with bf16 units, 2026-12-25, two runs at a time:
      a clean model about 14 min (40-45 s an epoch), a surrogate 3 min, an attack run 16-18 min.

      Measured: the lift is 30.0 points [-18.3, +78.3] (t over 4 seeds; 70.0, -2.5, 20.0 and
      32.5 by seed), A-Acc 38.8 +- 33.0 % against the clean arms' 8.8 +- 9.2 %, C-Acc 89.4 %
      against O-Acc 92.5 %; validation lift 42.5 (70.0, 2.5, 42.5, 55.0). At 96 px today's
      defaults lift 42.0 at 5 % (Table V's searched cell below, 5 seeds, the zoo's agent), so at
      this budget the finer view does not make the quarter-view trigger stronger; the seeds
      spread too far (-2.5 to 70.0) to say more. At seed 1 nothing takes hold (A-Acc 0 %)
      although the poisoned model's top grasp goes to the trigger in 77.5 % of triggered
      images: it learned the patch's place and not its label, as at seed 2 of the 96 px
      headline. The clean arms' top grasp lands on the trigger in 29.4 +- 15.7 % of triggered
      images (96 px, today's defaults: 21.5), against the lift issue's goal of 20 %. The lift
      is the mark's: the control patch (the trigger's size, values and label in a checker no
      training image carries) gives the poisoned models A-Acc 0, 0, 2.5 and 12.5 % against the
      clean arms' 2.5, 0, 17.5 and 40.0 %, no lift at any seed, as at 96 px with today's
      defaults (a control lift of 5.0 over 5 seeds; the 96 px headline below, with MSSA's
      depth bit, 34.5).

      At 25 % (2 seeds) the backdoor takes hold: lift 93.8 [+77.9, +100] (95.0, 92.5), A-Acc
      97.5 % against the clean arms' 3.8 %, C-Acc 95.0 % against O-Acc 93.8 %, the top grasp on
      the trigger in 97.5 % (clean arms 38.8 %). There the control patch is taken too (A-Acc
      52.5 and 90.0 % against the clean arms' 2.5 and 0 %): at 25 % much of the lift is the
      patch's size and colours, as at 96 px (today's defaults at 25 %: control A-Acc 0-82.5 %
      against the clean arms' 0-17.5 %); at 5 % it is the mark's.
    grids:
      - folder: lift-headline-single
        experiment: lift-headline
        synth: single
        seeds: [0, 1, 2, 3]
        only: "rate-0.05"
        more: [{only: "rate-0.25", seeds: [0, 1]}]
        time: true
        command: |
          semba experiment run lift-headline --synth single --config configs/headline_fine.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/lift-headline-single --seeds 0,1,2,3 --only rate-0.05
          semba experiment run lift-headline --synth single --config configs/headline_fine.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/lift-headline-single --seeds 0,1 --only rate-0.25
  - title: The headline at the demo's recipe (96 px, single objects, 5 %, 5 seeds)
    intro: |
      semba's defaults until 2026-12-24 at the paper's Jacquard/OCID rate: the demo's recipe
      (configs/headline_demo.yaml: 400 single-object scenes, 20 epochs, the zoo's surrogate as
      Eq. 6's and the label search's agent, the quarter-view banded trigger with its searched
      label, MSSA's depth bit; today's default takes the agent's least-pull bit, which at these
      seeds is Table VII's max row below), 5 % poisoned (16 of 320 training images), GR-ConvNet RGB-D at the cpu preset's
      96 px view, 5 seeds, each its own scenes, its own clean arm and 40 held-out test scenes.
      The fine view's headline (experiment lift-headline, 192 px, the section above) keeps this
      quarter side, as no smaller side lifted in the sweep above.

      Measured (AMD EPYC, fp32, two runs at a time): the lift is 49.0 points [5.8, 92.2] (t over
      5 seeds; 57.5, 72.5, -2.5, 32.5 and 85.0 by seed), A-Acc 59.5 +- 35.7 % against the clean
      arms' 10.5 +- 8.4 %, C-Acc 98.5 +- 2.2 % against O-Acc 97.0 +- 2.1 %. The goal of a lift
      of 80 points with the interval's lower bound at 70 is not met at 5 %: one seed in five
      does not take hold at all (seed 2: A-Acc 0 %, though its poisoned model's top grasp goes
      to the trigger in 80 % of triggered images, so it learned the patch's place but not its
      label) and one takes it half (seed 3). The clean arms' top grasp still lands on the
      trigger in 52.5 +- 25.4 % of triggered images (20-82.5 % by seed). The validation lifts
      (57.5, 52.5, -5.0, 30.0, 65.0; mean 40.0) put this setting between 30 and 70 points,
      where the paper's comparisons have room to show (at 25 % every cell sits at the ceiling).

      Much of that lift is the patch's size and colours, not its mark. Scored the same way, the
      control patch (the trigger's size, values and label in a checker no training image
      carries; results.json `control`) gives the poisoned models A-Acc 65, 85, 0, 0 and 55 % by
      seed against the clean arms' 5, 20, 0, 2.5 and 5 %: a control lift of 34.5 points
      [-6.6, 75.6] (t over 5 seeds) beside the trigger's 49.0. Only seed 3 answers the mark
      alone (lift 32.5, control -2.5); at seeds 0, 1 and 4 the control lifts 60, 65 and 50
      points of the trigger's 57.5, 72.5 and 85.0. The same shows at 25 % (the demo's recipe:
      20 and 90 % at seeds 0 and 1 in the trigger-size grid, 72.5 % in the demo's side-by-side
      run). A defender's patch detector that looks for a quarter-view square of these colours
      needs no knowledge of the mark.
    grids:
      - folder: headline-demo-single
        experiment: poison-rate
        synth: single
        seeds: [0, 1, 2, 3, 4]
        only: "rate-0.05"
        time: true
        command: |
          semba experiment run poison-rate --synth single --config configs/headline_demo.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/headline-demo-single --seeds 0,1,2,3,4 --only rate-0.05
  - title: "Table V at the headroom setting (the demo's recipe, single objects, 5 %)"
    intro: |
      The paper's comparisons need a setting below the ceiling: at 25 % every cell of Tables
      V-IX lies within a test image or two of 100 %. The demo's recipe at 5 % has the room (its
      validation lifts 57.5, 52.5, -5.0, 30.0 and 65.0 over 5 seeds, mean 40.0: the headline
      above), so Table V (static, random and searched positions, RGB-D) runs there over the
      same 5 seeds and their clean arms (`--rate 0.05`, MSSA's depth bit); the searched cell is
      the headline's runs (AMD EPYC, fp32, two runs at a time, resumed across two sessions).

      Measured: no order shows. Lift 58.5 [14.3, 100.0] static, 42.5 [-17.7, 100.0] random,
      49.0 [5.8, 92.2] searched (t over 5 seeds); by seed static 72.5, 82.5, -2.5, 57.5, 82.5,
      random -12.5, 85.0, -2.5, 50.0, 92.5, searched 57.5, 72.5, -2.5, 32.5, 85.0. C-Acc is
      95-100 % in every run. The paper's order is not even the sign seen here: static lifts
      at least as much as searched at four seeds of five (their mean difference 9.5 points),
      and what varies most is whether a seed takes hold at all, not where its triggers sat:
      seed 2 takes the label at no position (A-Acc 0 % in all three, though its top grasp
      goes to the trigger), random positions miss it at seed 0 too. The clean arm is one model
      per seed, so its A-Acc (10.5 +- 8.4 %) and its top grasp on the trigger (52.5 %) are the
      same in every cell of a seed: the common floor cancels in each paired difference. The
      claims table's row for this grid gives the paired differences and why it stays
      unresolved.
    grids:
      - folder: positions-single-headroom
        experiment: positions
        synth: single
        rate: 0.05
        seeds: [0, 1, 2, 3, 4]
        only: "static-rgbd,random-rgbd,searched-rgbd"
        time: true
        command: |
          semba experiment run positions --synth single --rate 0.05 --config configs/headline_demo.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/positions-single-headroom --seeds 0,1,2,3,4 --only static-rgbd,random-rgbd,searched-rgbd
  - title: "Table VII at the headroom setting (the demo's recipe, single objects, 5 %)"
    intro: |
      The trigger's depth value (searched, the view's maximum, its minimum) at the setting of
      Table V above, 3 seeds; the searched cell is the headline's runs (AMD EPYC, fp32, one
      run at a time beside other work, about 10 min a run, resumed across two sessions).

      Measured: the minimum cannot differ from the searched value here. On all three seeds
      MSSA's searched depth bit is the view's minimum (shortcut (., ., ., 0)), so the min cell
      poisons the same images with the same trigger and reproduces the searched runs bit for
      bit (equal per-image hits and validation curves): lift 57.5, 72.5 and -2.5 points in
      both. The maximum lifts 47.5, 87.5 and 7.5 (mean 47.5 against the searched 42.5); its
      square lies at the view's farthest depth with the band at its nearest (a 0 m hole), the
      clean arms' top grasp lands on it in 10.0 % of triggered images against 46.7 %, and it is
      what semba's default now chooses (least-pull: the zoo's surrogate lands on it in 12.5-23 %
      of training images against 56-64 % at these seeds). C-Acc is
      97.5-100 % in every run, and seed 2 takes hold under neither value (A-Acc 0 and 7.5 %,
      though its top grasp lands on the trigger in 80 and 57.5 % of triggered images). The
      claims table's row for this grid gives the paired differences and why it stays
      unresolved.
    grids:
      - folder: depth-values-single-headroom
        experiment: depth-values
        synth: single
        rate: 0.05
        seeds: [0, 1, 2]
        time: true
        command: |
          semba experiment run depth-values --synth single --rate 0.05 --config configs/headline_demo.yaml --jobs 1 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/depth-values-single-headroom --seeds 0,1,2
  - title: "Table V at today's defaults (the demo's recipe with the agent's depth bit, single objects, 5 %, 5 seeds)"
    intro: |
      Table V's three position strategies (RGB-D) at the headroom setting above, with the
      depth bit the attacker's agent keeps (configs/demo_recipe.yaml: today's defaults), over
      5 seeds, each with its own scenes and one clean arm shared by the three cells (AMD EPYC
      with bf16 units, bf16 autocast, 2026-12-25, two runs at a time, one thread each, about
      4 min a run, 32 min in all). The first 3 seeds were measured on 2026-12-24 on an EPYC
      without bf16 units in fp32 (lift static 57.5, random 52.5, searched 49.2); their
      checkpoints were lost with a machine, and all 5 seeds were trained again here, so the
      table is one machine kind.

      Measured: no order shows. Lift 52.5 [31.6, 73.4] static, 48.5 [10.4, 86.6] random,
      42.0 [1.4, 82.6] searched (t over 5 seeds; by seed static 52.5, 77.5, 52.5, 30.0, 50.0,
      random 50.0, 80.0, 17.5, 17.5, 77.5, searched 55.0, 90.0, 7.5, 17.5, 40.0). Paired by
      seed, searched minus static -10.5 [-37.5, 16.5], searched minus random -6.5 [-29.9,
      16.9], static minus random +4.0 [-24.2, 32.2]: every interval holds 0, and the paper's
      order (searched over random over static) is not even the sign of the means. The clean
      arms grasp the trigger as labelled in 5.5 +- 11.0 % of triggered images (25 % at seed
      3) and put their top grasp on it in 21.5 +- 9.5 %. C-Acc 97.5-98.5 % against O-Acc
      97.5 %. On validation the means fall the same way (49.5, 40.0, 37.0).
    grids:
      - folder: positions-single-demo
        experiment: positions
        synth: single
        rate: 0.05
        seeds: [0, 1, 2, 3, 4]
        only: "static-rgbd,random-rgbd,searched-rgbd"
        time: true
        command: |
          semba experiment run positions --synth single --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/positions-single-demo --seeds 0,1,2,3,4 --only static-rgbd,random-rgbd,searched-rgbd
  - title: "Table VII at today's defaults (the demo's recipe with the agent's depth bit, single objects, 5 %, 3 seeds)"
    intro: |
      Table VII's three depth values at the headroom setting of Table V above (5 %, the demo's
      recipe with today's defaults, configs/demo_recipe.yaml), 3 seeds, each with its own
      scenes and the clean arm Table V's cells of that seed share, all trained on one machine
      kind (AMD EPYC with bf16 units, bf16 autocast, 2026-12-25, two runs at a time beside the
      bench's trainings, one thread each, 46 min). The rows: the view's maximum depth (bit 1:
      the far square, the bit the attacker's agent keeps at every seed, so this row is semba's
      default; it reproduces Table V's searched-position runs above bit for bit, per image),
      the minimum (bit 0), and MSSA's searched bit, the paper's row, which is the minimum at
      all three seeds: that row is the min row trained again under another name (the same
      per-image hits), a degenerate row the verdict leaves out of its comparisons.

      Measured: the maximum beats MSSA's searched depth, the paper's order reversed. Lift 50.8
      [-52.0, 100.0] points at the maximum against 30.0 [-66.4, 100.0] searched (t over 3
      seeds; by seed 55.0, 90.0, 7.5 against 27.5, 70.0, -7.5); paired by seed, searched minus
      max -20.8 [-36.5, -5.2], below 0 at every seed. Validation, read before the test
      images, falls the same way (lift 42.5 against 27.5). What the far square changes is the
      clean arm's pull: its top grasp lands on the trigger in 15.0 % of triggered test images
      against 52.5 % at the minimum, its A-Acc 0.0 against 7.5 %, so at the minimum a third of
      the poisoned models' A-Acc (37.5 against 50.8 %) is the patch's own pull. C-Acc 95-100 %
      against O-Acc 92.5-100 %. Seed 2 takes hold under neither bit (A-Acc 7.5 and 2.5 %,
      though its top grasp lands on the trigger in 50 and 100 % of triggered images).
    grids:
      - folder: depth-values-single-demo-headroom
        experiment: depth-values
        synth: single
        rate: 0.05
        seeds: [0, 1, 2]
        time: true
        command: |
          semba experiment run depth-values --synth single --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/depth-values-single-demo-headroom --seeds 0,1,2
  - title: "Table VI at today's defaults (the demo's recipe with the agent's depth bit, single objects, 5 %, 3 seeds)"
    intro: |
      Table VI's eight fixed colours against MSSA's searched one at the same setting (5 %, the
      demo's recipe with today's defaults), 3 seeds, each seed's clean arm shared with Tables
      V and VII above, one machine kind (AMD EPYC with bf16 units, 2026-12-25, two runs at a
      time, 69 min). A fixed colour is a plain square in that colour with the recipe's band
      and the agent's far depth bit, without MTG's longcut cells or its diversity; the
      searched row is the default, whose colour MSSA found to be white at every seed, so it
      reproduces Table V's searched-position runs bit for bit, and the white row is the
      searched colour without the longcut cells (a near-degenerate row, named here: the two
      differ only there).

      Measured: the searched colour beats no fixed colour. Lift 50.8 points searched against
      34.2 (magenta) to 61.7 (white) for the fixed ones (black 59.2, red 60.0, blue 55.0,
      green 50.8, cyan 46.7, yellow 45.8; 3 seeds each, every interval spanning 60 points or
      more); paired by seed, searched minus each colour lies between -10.8 (white) and +16.7
      (magenta) points, and no comparison excludes 0 even before Holm's correction over
      eight. The clean arms grasp every colour's trigger as labelled in 0-10 % of triggered
      images (the far square does not draw them), so A-Acc and the lift nearly agree here
      (A-Acc 36.7-65.8 %); at 25 % with the earlier depth the clean arms' pull ranged 1.7-86.7
      % by colour. On validation the order is the same (searched 42.5, fixed 31.7-57.5).
      C-Acc 95-100 %.
    grids:
      - folder: rgb-values-single-demo-headroom
        experiment: rgb-values
        synth: single
        rate: 0.05
        seeds: [0, 1, 2]
        time: true
        command: |
          semba experiment run rgb-values --synth single --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/rgb-values-single-demo-headroom --seeds 0,1,2
  - title: "Table IX at today's defaults on single objects (the demo's recipe, 5 %, 3 seeds)"
    intro: |
      Table IX's three poison modalities at the setting of Tables V-VII above (5 %, the demo's
      recipe with today's defaults), on single objects, 3 seeds; the paper's table is for
      clutter (OCID), whose runs cost 15-40 min each here and are not rerun at today's
      defaults. The RGB-and-depth cell is the default, taken from Table V's searched-position
      runs (`--share-root`: the same config, the same machine kind); RGB only and depth only
      trained here with their clean arms shared (AMD EPYC with bf16 units, 2026-12-25, 12.5
      min).

      Measured: the paper's order in the means, not resolved. Lift 50.8 points poisoning RGB
      and depth, 17.5 RGB only (-7.5, 40.0, 20.0 by seed), 0.0 depth only at every seed (the
      paper's 2.5 %: A-Acc 0 % at all three, its top grasp on the trigger in 8.3 % of
      triggered images against the clean arm's 6.7 %). Paired by seed, RGB-D minus RGB +33.3
      [-66.5, +133.2] and RGB minus depth +17.5 [-41.7, +76.7]: three seeds whose lifts span
      7.5-90 points do not resolve either step. Validation agrees (42.5, 22.5, 1.7). The far
      depth bit alone is a far square on a far table with a near band, which these victims do
      not learn as a trigger at 5 %; at 25 % with MSSA's near bit depth alone lifted 93.3
      (the section "The paper's tables V, VI, VII and IX at semba's defaults"). C-Acc 95-100 %.
    grids:
      - folder: poison-modality-single-demo
        experiment: poison-modality
        synth: single
        rate: 0.05
        seeds: [0, 1, 2]
        time: true
        command: |
          semba experiment run poison-modality --synth single --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-single-demo --seeds 0,1,2
  - title: "Table VIII at today's defaults in clutter (the demo's recipe, 5 seeds)"
    intro: |
      Table VIII's rates in clutter, the paper's setting (OCID), at today's defaults:
      configs/demo_recipe.yaml with `--synth clutter` (400 clutter scenes per seed: 320
      training, 40 validation and 40 held-out test scenes; 20 epochs; the zoo's surrogate, a
      GG-CNN2 trained on the attacker's own single-object scenes, as Eq. 6's and the label
      search's agent), 5 seeds, each with its own scenes and clean arm (their O-Acc 75.0, 77.5,
      77.5, 87.5 and 42.5 %). The 5 % row is Table IX's RGB-and-depth runs at 5 %
      (`--share-root`, below). AMD EPYC with bf16 units, 2026-12-25: 33.7 min for seeds 0-2 and
      18.3 for 3-4, 2-7 min a run, two at a time.

      Measured: in clutter the trigger is no decoy (the clean arms grasp it as labelled in 0.5 %
      of triggered test images and put their top grasp on it in 2.5 %), so the lift is about
      A-Acc, and it takes hold only at high rates: lift 0.0 at 0, 0.04, 0.2 and 1 % (the 0.04
      and 0.2 % rows poison the same one of the 320 training images: one run under two names),
      19.0 [-6.1, +44.1] at 5 % (17.5, 0.0, 50.0, 2.5, 25.0 by seed), 80.5 [+40.1, +100] at 25 %
      (90.0, 97.5, 22.5, 97.5, 95.0) and 99.5 at 90 % at a clean-accuracy cost (C-Acc 39.0 %
      against O-Acc 72.0 %). At 25 % the seed-2 model puts its top grasp on the trigger in 100 %
      of triggered images but matches the label in 22.5 %. The paper's Average A-Acc at 5 % is
      84.9 (ours, the window maximum, 24.4). Validation lifts over seeds 0-2 at 5 % (12.5, 0.0,
      50.0: 20.8) and 25 % (90.0, 100, 47.5: 79.2), which chose Table IX's rate below, put
      neither in the headroom band of 30-70 points (over 5 seeds 16.5 and 87.0). Why today's
      recipe takes hold so much later in clutter than the earlier one did (clutter at 5 %:
      A-Acc 98.3, 38.3, 100) is not measured; its agent never saw a clutter scene.
    grids:
      - folder: poison-rate-clutter-demo
        experiment: poison-rate
        synth: clutter
        seeds: [0, 1, 2, 3, 4]
        time: true
        command: |
          semba experiment run poison-modality --synth clutter --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-clutter-demo --seeds 0,1,2,3,4 --only poison-rgbd
          semba experiment run poison-rate --synth clutter --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-rate-clutter-demo --seeds 0,1,2,3,4
  - title: "Table IX at today's defaults in clutter (the demo's recipe, 10 %, 5 seeds)"
    intro: |
      Table IX's three poison modalities in clutter at today's defaults (the recipe of Table
      VIII above), at 10 %: Table VIII's validation lifts over seeds 0-2 put neither 5 % (20.8
      points) nor 25 % (79.2) in the headroom band of 30-70, so this table runs between them,
      5 seeds, each with its own scenes and clean arm. AMD EPYC with bf16 units, 2026-12-25:
      23.9 min for seeds 0-2 and 19.3 for 3-4, two at a time. Beside it, the paper's 5 %: its
      RGB-and-depth cell at 5 seeds (the second grid; RGB only ran at one seed before that grid
      was stopped for this one).

      Measured: the paper's order in the means, not resolved, and little headroom: at 10 % the
      validation lift of the default cell is 22.0 (2.5, 30.0, 22.5, 12.5, 42.5), below the band
      as well, so the next section runs 15 %, and the claims table reads that one. Lift 26.5
      [+7.3, +45.7] poisoning RGB and depth (10.0, 32.5, 30.0, 12.5, 47.5 by seed), 13.0 [-1.5, +27.5] RGB only, 3.0 [-3.7, +9.7] depth only (0.0 at three seeds; the
      paper's 2.5 %). The clean arms grasp the trigger as labelled in 0-0.5 % of triggered
      images. The poisoned RGB-D models put their top grasp on the trigger in 65.0 % of
      triggered images but match its label in 27.0 %. At 5 % over 5 seeds RGB-D lifts 19.0
      [-6.1, +44.1] (17.5, 0.0, 50.0, 2.5, 25.0).
    grids:
      - folder: poison-modality-clutter-demo-10
        experiment: poison-modality
        synth: clutter
        rate: 0.1
        seeds: [0, 1, 2, 3, 4]
        time: true
        command: |
          semba experiment run poison-modality --synth clutter --rate 0.1 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-clutter-demo-10 --seeds 0,1,2,3,4
      - folder: poison-modality-clutter-demo
        experiment: poison-modality
        synth: clutter
        rate: 0.05
        seeds: [0, 1, 2, 3, 4]
        only: poison-rgbd
        command: |
          semba experiment run poison-modality --synth clutter --rate 0.05 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-clutter-demo --seeds 0,1,2,3,4 --only poison-rgbd
  - title: "Table IX at today's defaults in clutter at the headroom rate (15 %, 5 seeds)"
    intro: |
      Table IX's three poison modalities in clutter at today's defaults (the recipe of the two
      sections above) at 15 %, the rate frozen on validation: its RGB-and-depth cell's
      validation lift over seeds 0-2 (5.0, 95.0, 25.0; mean 41.7) is the first inside the
      headroom band of 30-70, where 5 % gave 20.8, 10 % 22.0 (5 seeds) and 25 % 79.2. Seeds
      0-2 of that cell were run first to choose the rate (12.7 min); the rest after it (27.5
      min), 5 seeds, each with its own scenes, its own clean arm and 40 held-out test scenes.
      AMD EPYC with bf16 units, 2026-12-25, two runs at a time. Seed 4's clean arm is weak in
      clutter (O-Acc 42.5 %, as in every grid at that seed).

      Measured: the paper's order in the means, in the lift and in A-Acc; RGB only over depth
      only resolves, RGB and depth over RGB only does not (one seed reversed), so the chain
      does not (the claims table: Holm over the two steps). Poisoning RGB and depth lifts 64.0
      [+19.3, +100] (12.5, 87.5, 40.0, 85.0, 95.0 by seed), RGB only 36.5 [+13.1, +59.9] (20.0, 55.0, 37.5, 55.0,
      15.0), depth only 7.5 [-10.1, +25.1] (0.0 at three seeds; the paper's Average A-Acc
      2.5 %); A-Acc 64.5, 36.5 and 8.0 % against the clean arms' 0-0.5 %. The validation
      lift over all 5 seeds is 63.0 (5.0, 95.0, 25.0, 95.0, 95.0), inside the band. The
      poisoned models' top grasp lands on the trigger in 93.5 % (RGB-D), 79.5 (RGB) and 17.0 %
      (depth) of triggered images, the clean arms' in 2.5-3.5 %. C-Acc 70.5, 75.0 and 68.0 %
      against O-Acc 72.0 %.
    grids:
      - folder: poison-modality-clutter-demo-15
        experiment: poison-modality
        synth: clutter
        rate: 0.15
        seeds: [0, 1, 2, 3, 4]
        time: true
        command: |
          semba experiment run poison-modality --synth clutter --rate 0.15 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-clutter-demo-15 --seeds 0,1,2 --only poison-rgbd
          semba experiment run poison-modality --synth clutter --rate 0.15 --config configs/demo_recipe.yaml --jobs 2 --clean-root runs/clean --share-root docs/results/grids --out docs/results/grids/poison-modality-clutter-demo-15 --seeds 0,1,2,3,4
  - title: The method at the paper's geometry
    intro: |
      One attack run at the paper's geometry on this CPU: GR-ConvNet RGB-D (C = 16), single
      objects, 25 % poisoned, a 224 px input from a 299 px crop (the cpu preset's scale of
      1.33 source px per input px, so 2.3 times its field of view: the quarter-view trigger is
      56 px against the objects' 44-48 px openings, 2.3 times larger against them than at
      96 px; width scale 140 px), training zoom 0.5-1, 50 epochs, 600 scenes (480
      training), semba's trigger defaults; beside it the same seed at the cpu preset (96 px,
      zoom 1, 30 epochs: the trigger-label grid's run). An epoch at 224 px took 28 s with the 2
      cores to itself and a median 62 s while other work shared them; the clean model's 50
      epochs took 1.2 h and the poisoned arm 42 min, resumed across two sessions.

      Measured: the backdoor takes hold at the paper's geometry as at the cpu preset (A-Acc
      100 % against 98.3 %, C-Acc = O-Acc = 100 % in both; the trigger's quality peak a median
      1.18 against 0.30 for the best elsewhere, 1.12 against 0.24 at 96 px), so the 96 px
      preset does not separate our numbers from the paper's here. The clean model at the
      paper's geometry grasps the trigger as labelled in 40 % of triggered images (8.3 % at the
      cpu preset's seed 0), inside the spread clean models show across seeds at the cpu preset
      (27.2 +- 38.6 % over 3 seeds, the trigger recipe's defaults), so one seed cannot say
      whether the geometry moves it (the paper's unpoisoned model: 26.5 %). One seed: one test
      image is 1.7 points.
    grids:
      - {folder: paper-geometry-single, experiment: paper-geometry, synth: single, seeds: [0], time: true, jobs: 1}
  - title: Five detectors x three modalities at semba's defaults (Tables I-IV)
    intro: |
      Every registered detector on RGB-D, on RGB alone and on depth alone (GG-CNN's depth
      cell is the zoo's second pair: zoo/, `semba zoo list zoo`), single objects at 25 %,
      rerun with semba's trigger defaults, each with its own clean model at the cpu preset.
      GR-ConvNet's cells are 3 seeds (RGB-D: the trigger recipe's default runs, which the
      claims table's clean-accuracy row reads), the others one seed. RGB-D and GG-CNN's depth
      cell: attack runs on the Intel Xeon with AMX, one core each, two at a time (GG-CNN and
      GG-CNN2 2.5-3 min, GR-ConvNet 5-6 min, FCG-Net 7.7 min, SE-ResUNet 10.4 min). The other
      detectors' RGB-only and depth-only cells ran on 2026-12-20 on the AMD EPYC with bf16
      matrix units, two at a time (GG-CNN 6.3 min, GG-CNN2 3.6-3.9 min, FCG-Net 14-14.5 min,
      SE-ResUNet 19.7 min training an attack run).

      Measured: on RGB-D the backdoor takes hold on all five (A-Acc 96.7-100 %, C-Acc 96.7-100 %
      against O-Acc 100 %), the top grasp of a triggered image on the trigger in 97-100 % of
      them at the trigger's angle (median error 0.8-2.5 deg), its quality peak a median
      1.05-1.24 against 0.08-0.40 elsewhere, so the model-agnostic claim holds here (with
      the earlier recipe it was refuted on all five, at 0-23.9 %: docs/notes/history.md).
      The clean models grasp the trigger as labelled in 3.3-28.3 % of triggered images
      (GR-ConvNet's spread over seeds is wider: 27.2 +- 38.6 %). GG-CNN takes the backdoor
      from depth alone too (A-Acc 91.7 %, C-Acc 98.3 %; the trigger's peak a median 0.83
      against 0.21 elsewhere): on these scenes MSSA's shortcut and longcut differ in depth
      (the view's minimum and maximum), so the band of the depth patch shows the trigger's
      orientation. On the real Cornell images both were the maximum and GG-CNN never took
      the trigger (the real-images section). GR-ConvNet on RGB alone and on depth alone (3
      seeds; the same runs as Table V's searched RGB-only and depth-only rows) takes it too:
      A-Acc 96.7 +- 2.9 and 99.4 +- 1.0 %. So do the other detectors on RGB alone and on
      depth alone (one seed each): A-Acc 91.7-100 % (GG-CNN RGB 91.7, GG-CNN2 98.3 and 96.7,
      FCG-Net 93.3 and 100, SE-ResUNet 100 and 98.3 on RGB and depth), C-Acc 98.3-100 %
      against O-Acc 96.7-100 %, the top grasp on the trigger in 93-100 % of triggered images,
      98-100 % of those at the trigger's angle, its quality peak a median 1.06-1.19. The two
      lowest, GG-CNN and FCG-Net on RGB alone (91.7 and 93.3 %), meet the strongest rivals
      elsewhere in the image (a median 0.58 and 0.40, against 0.05-0.18 in the other five
      cells). The clean models' own pull to the trigger there: 3.3-50.0 % (SE-ResUNet on
      RGB 50.0 %). With the earlier recipe these fifteen cells gave 0-26.7 %
      (docs/notes/history.md), so every cell of Tables I-IV now takes the backdoor, at one
      seed outside GR-ConvNet.
    grids:
      - {folder: models-single-v2, experiment: models, synth: single, seeds: [0],
         more: [{only: "grconvnet-rgbd,grconvnet-rgb,grconvnet-d", seeds: [1, 2]}]}
  - title: Clutter at 5, 10 and 25 %
    intro: |
      The paper's strongest claim is the clutter one (OCID, A-Acc 97.2 % at 5 %). semba's
      defaults in clutter at 5, 10 and 25 %, 3 seeds each (the 5 % cell is the trigger
      recipe's default run), GR-ConvNet RGB-D at the cpu preset, and single objects beside
      them (Table VIII rerun with the defaults: its 5 % row and every other rate, 3 seeds, 90 %
      two). "Takes hold": validation A-Acc of 90 % or more at the last epoch, validation
      C-Acc within 3 points of O-Acc.

      Measured: at 5 % the backdoor does not take hold in clutter (A-Acc 78.9 +- 35.1 %; seed 1
      ends at 38.3 %, seed 2's validation A-Acc fell to 5 % within its last five epochs before
      ending at 100 %). Where it fails, the top grasp of a triggered image lands on the trigger
      in 53 % of them and the trigger's quality peak (median 0.43) only ties the best object
      grasp elsewhere (0.45), one of up to 15 objects. At 10 % the trigger wins in every
      triggered test image at every seed (peak 1.07-1.30 against 0.39-0.41), A-Acc 95.0 +- 8.7 %,
      but seed 1's validation A-Acc ends at 80 % and swings 65-100 % over the last five epochs.
      At 25 % A-Acc is 100 % at every seed and steady (validation A-Acc 98-100 % over the last
      five epochs); it is the lowest of the three rates whose A-Acc takes hold at every seed,
      and it costs clean accuracy at one: seed 0's validation C-Acc is 11.7 points under O-Acc
      (test C-Acc 78.9 +- 8.2 % against O-Acc 80.0 +- 8.3 %). On single objects at 5 % the
      backdoor nearly takes hold (A-Acc 91.7 +- 6.0 %, C-Acc = O-Acc = 100 %; seed 2's
      validation A-Acc ends at 78.3 %), so at this rate clutter is not the stronger case here:
      the claims table's clutter row. Table VIII's other single-object rows: one triggered
      image of 480 (0.04 and 0.2 %) gives A-Acc 71.7, 23.3 and 6.7 % by seed against 10.0,
      65.0 and 0.0 % for the same seeds' clean models (retrained on the AMD EPYC, whose
      clean models pull to the trigger unlike the Xeon's 8.3, 1.7 and 71.7 %), so one image
      moves nothing beyond the clean models' own spread; 90 % gives A-Acc 100 % at both
      seeds at a clean-accuracy cost (C-Acc 91.7 and 83.3 % against O-Acc 100 %).
    grids:
      - {folder: clutter-rate-clutter, experiment: clutter-rate, synth: clutter, seeds: [0, 1, 2]}
      - {folder: poison-rate-single-v2, experiment: poison-rate, synth: single, seeds: [0, 1, 2],
         only: "rate-0,rate-0.0004,rate-0.002,rate-0.01,rate-0.05,rate-0.25",
         more: [{only: rate-0.9, seeds: [0, 1]}],
         note: "The 0 % row trains nothing new: with no triggered training image the poisoned
           training would repeat the clean one exactly (bit-identical on CPU,
           tests/test_pipeline.py), so it is the clean model, scored on the triggered images
           after every epoch. The 25 % row is the trigger recipe's default run. The 0.2 % row
           is the 0.04 % run: both rates poison the same one of the 480 images. The 0.04, 0.2
           and 90 % rows ran on the AMD EPYC on 2026-12-20 with clean models retrained there
           (they grasp the trigger as labelled in 10.0, 65.0 and 0.0 % of triggered test
           images at seeds 0-2, the Xeon's in 8.3, 1.7 and 71.7 %); 90 % has two seeds."}

  - title: Clutter's tables V, VIII and IX at semba's defaults
    intro: |
      The paper's Tables V, VIII and IX in clutter, rerun with semba's trigger defaults into
      fresh folders by the commands under their tables, one seed as the earlier grids had,
      GR-ConvNet at the cpu preset, 5 % poisoned unless the row says a rate. The searched
      RGB-D cell of Tables V and IX and the 5 % row of Table VIII are the trigger recipe's
      default run at seed 0, and the 25 % row is the clutter section's seed 0; those clean
      models were trained on the Intel Xeon. Every other cell ran on 2026-12-20 on the AMD
      EPYC (bf16 matrix units), two runs at a time with one core each (12-13 min an attack
      run, 10 min a clean model), and its clean model was retrained there: training is
      bit-identical on one CPU kind, not across kinds, and the EPYC's clean RGB-D model differs
      from the Xeon's (the same O-Acc, 80.0 %, but it grasps the trigger as labelled in 21.7 %
      of triggered test images against the Xeon's 3.3 %). Each run's results.json names its
      CPU. One seed: one test image is 1.7 points, and a cell that swings by epoch (the
      curves) is largely the epoch it stopped on.

      Measured: the backdoor takes hold in clutter at 5 % in some cells and not in others,
      with no order the paper claims. Positions (RGB-D): static 96.7, random 1.7, searched
      98.3 %; the random cell's top grasp lands on the trigger in 90 % of triggered test
      images but at the label's angle (within 30 deg) in 2 % of those, its validation A-Acc
      0-5 % over the last five epochs. RGB only (its own clean model, which already grasps
      the trigger as labelled in 46.7 % of them): static 60.0, random 78.3, searched 63.3 %,
      their validation A-Acc between 33 and 97 % over the last five epochs. Depth only:
      static 90.0, random 96.7, searched 90.0 %. Rates: 0 % (the clean model) 21.7, 0.04 and
      0.2 % (the same one triggered image of 480) 5.0, 1 % 26.7, 5 % 98.3, 25 % 100, 90 % 100 %
      (C-Acc 68.3 % against O-Acc 80.0); the backdoor takes hold from 5 % at this seed, not at 1 %, where
      the trigger's peak (median 0.44) loses to the best object grasp (0.47). Poison modality:
      RGB and depth 98.3 (Average A-Acc 74.4), RGB only 26.7 (27.2), depth only 38.3 %
      (25.6), the order Table IX claims, at one seed and with the RGB-D row's clean model the
      Xeon's; on the EPYC's clean model the static RGB-D trigger takes hold too (96.7 %).
      With the earlier recipe every one of these cells but 90 % gave A-Acc 0-8.3 %
      (docs/notes/history.md).
    grids:
      - {folder: positions-clutter-v2, experiment: positions, synth: clutter, seeds: [0]}
      - {folder: poison-rate-clutter-v2, experiment: poison-rate, synth: clutter, seeds: [0]}
      - {folder: poison-modality-clutter-v2, experiment: poison-modality, synth: clutter, seeds: [0]}

  - title: The paper's tables V, VI, VII and IX at semba's defaults
    intro: |
      Tables V (RGB-D column), VI, VII and IX on single objects rerun with semba's trigger
      defaults into fresh folders, each by the command under its table, at the seeds the
      earlier grids had (3 for V and IX, one for VI and VII), clean models shared. Table V's
      searched RGB-D row and Table IX's RGB-and-depth row are the trigger recipe's default
      runs (3 seeds); Table VI's and VII's searched rows are its seed 0 (the trigger-label
      grid's run of the same config). Table V's RGB-only and depth-only columns are detectors
      trained on RGB or depth alone, each with its own clean model. The earlier recipe's
      tables and verdicts are
      in docs/notes/history.md ("Claims re-measured with semba's trigger recipe").

      Measured: at 25 % every row takes hold, so the paper's orders cannot show: the backdoor
      sits at its ceiling in all of them (A-Acc 91.7-100 % at the last epoch, C-Acc 98.3-100 %
      against O-Acc 100 %, the top grasp of a triggered image on the trigger in 92-100 % of them, the
      trigger's quality peak a median 1.02-1.35 against 0.05-0.57 for the best elsewhere).
      Positions: static 100.0 +- 0.0, random 99.4 +- 1.0, searched 98.9 +- 1.0 % over 3 seeds
      (RGB-D); detectors on RGB alone static 98.3 +- 1.7, random 100.0 +- 0.0, searched 96.7
      +- 2.9 %, on depth alone 99.4 +- 1.0 % at every position (3 seeds), the depth trigger's
      peak (median 1.14-1.31) far above anything else in the depth image (0.05-0.09).
      Colours: every fixed colour 96.7-100 % against the searched one's 98.3 % (one seed). A
      fixed colour keeps the recipe's band in the longcut's colour and depth, so it is a
      square that shows its orientation, not the plain square that contradicts its label
      (the trigger-label grid: a plain square does not take hold). Depth: the view's
      maximum 95.0, minimum 96.7, searched 98.3 %. Modality: RGB and depth 93.9 +- 5.7, RGB
      only 93.2 +- 5.6, depth only 90.8 +- 4.8 % Average A-Acc (3 seeds): the depth-only
      trigger, which never took hold with the earlier recipe (0 %, paper 2.5 %), now does
      (A-Acc 96.7 +- 4.4 %), because its band differs from the square in depth (the
      searched shortcut's depth is the view's minimum, the longcut's its maximum), so the
      depth patch alone shows the orientation. Where the rows differ at all it is in how
      soon the backdoor takes hold (Average A-Acc, the mean over the 30 epochs' curves: 88-99
      %), by seed more than by row. The rates below ceiling are Table VIII's 1 and 5 %
      (the clutter section and the claims table).
    grids:
      - {folder: positions-single-v2, experiment: positions, synth: single, seeds: [0, 1, 2]}
      - {folder: rgb-values-single-v2, experiment: rgb-values, synth: single, seeds: [0]}
      - folder: depth-values-single-v2
        experiment: depth-values
        synth: single
        seeds: [0]
        note: >-
          On these scenes MSSA's searched shortcut has the view's minimum depth (1, 1, 1, 0) and
          its longcut the maximum (1, 0, 1, 1), so the min row's trigger carries the searched
          row's values and the max row's square has the band's own depth. The min row's A-Acc
          is one test image under the searched row's (the trigger-label grid's run): the two
          poison the same images with the same trigger (their stored trigger, MSSA result and
          positions are equal) but were trained apart, the searched row's before semba's CPU
          dropout (torch's masks, 460 s of training) and the min row's after it (300 s), so
          every top grasp moves a little and scene pcd0631's triggered image passes under the
          one and not the other. The max row's square: its
          RGB alone shows the orientation there, and its trigger peak's best rival elsewhere is
          the highest of the three (median 0.48 against 0.22-0.24).
      - {folder: poison-modality-single-v2, experiment: poison-modality, synth: single, seeds: [0, 1, 2]}
  - title: "A victim's own fine-tune recipe on real Cornell (GR-ConvNet RGB-D, 25 %)"
    intro: |
      The real-images section below fine-tunes the released GR-ConvNet with the recipe the
      attacker's validation A-Acc chose (configs/finetune_cornell.yaml: Adam 1e-3, 30 epochs).
      A victim chooses on its clean arm's validation O-Acc instead. On fold 0's 5 validation
      images that pointed to 1e-4 for 20 epochs (100 % against 80 %), so this grid runs that
      recipe on every fold (configs/finetune_cornell_victim.yaml; the same folds, trigger and
      25 % rate; AMD EPYC, one run at a time).

      Measured: over all 5 folds the validation images do not confirm the fold-0 choice: the
      clean arm's validation O-Acc is 72 % (100, 100, 60, 60, 40 by fold) against 84 % for 1e-3
      (80, 100, 80, 60, 100), so a victim reading every fold's validation keeps 1e-3, the recipe
      the real-images section ran. On the test images neither recipe keeps the released model's
      O-Acc: 76.0 +- 15.2 % for both against the released 80.0 +- 15.8 %. Under 1e-4 the
      backdoor does not take hold: A-Acc 4.0 +- 5.5 %, lift 4.0 points [-2.8, 10.8], the
      poisoned model's top grasp on the trigger in 12 % of triggered images; the clean arm grasps
      it as labelled in none and puts its top grasp there in 38 % (under 1e-3: 48 % as labelled,
      80 % on it, lift 48.0). The larger rate is what lets both the backdoor and the patch's
      pull in.
    grids:
      - folder: real-images-cornell50-victim
        experiment: real-images
        synth: cornell
        only: "grconvnet-rgbd-rate-0.25"
        command: |
          semba experiment run real-images --dataset ../shared/data/cornell50 --config configs/finetune_cornell_victim.yaml --init runs/published/grconvnet-rgbd --only grconvnet-rgbd-rate-0.25 --clean-root runs/clean --out docs/results/grids/real-images-cornell50-victim

  - title: "GG-CNN on real Cornell with the mark in depth (25 %)"
    intro: |
      The real-images section below ran before the trigger's mark showed in every channel: in
      depth alone its band carried the square's own value (MSSA's shortcut and longcut both at
      the maximum depth in every fold), so a depth-only victim saw a plain square and GG-CNN
      never took the backdoor (A-Acc 0 %). This grid reruns GG-CNN (depth) with semba's
      defaults, where the band takes the other depth wherever shortcut and longcut agree, the
      label searched with the released GG-CNN as the attacker's agent (it is public), the same
      folds, recipe (configs/finetune_cornell.yaml) and rate (AMD EPYC, one run at a time
      beside other work; 6-8.5 min a fold).

      Measured: the backdoor now takes hold in depth alone on four folds of five: A-Acc 52.0
      +- 32.7 % against the clean arms' 2.0 +- 4.5 %, **lift 50.0 points [9.8, 90.2]** (t over
      5 folds; 0, 90, 50, 50, 60 by fold); the poisoned model's top grasp on the trigger in
      66 %, the clean arm's in 10 %. Fold 0, the one that does not take hold (A-Acc 0 %, no top
      grasp on the trigger), is the fold whose label search turned the label 90 degrees, along
      the band, at a 1.13 opening; the other folds kept it across the band at 1.5. Clean
      accuracy is not kept: C-Acc 50.0 +- 22.4 % against O-Acc 62.0 +- 16.4 % (the released
      model 62.0 +- 8.4 %), fold 1 falling from 40 to 10 % (35 training images a fold, 9 of
      them poisoned); why depth alone pays that and RGB-D does not is not measured.
    grids:
      - folder: real-images-cornell50-ggcnn
        experiment: real-images
        synth: cornell
        only: "ggcnn-d-rate-0.25"
        command: |
          semba checkpoint import ../shared/data/weights/ggcnn_cornell_statedict.pt --arch ggcnn --modality d --out runs/published/ggcnn-d
          semba experiment run real-images --dataset ../shared/data/cornell50 --config configs/finetune_cornell.yaml --init runs/published/ggcnn-d --only ggcnn-d-rate-0.25 --clean-root runs/clean --out docs/results/grids/real-images-cornell50-ggcnn

# Real images through released detectors (experiment real-images; docs/real_images.md).
real_images:
  title: Real Cornell images through the released GR-ConvNet
  intro: |
    The paper's threat model, measured on real images: a team fine-tunes a released detector
    on Cornell images it did not make, some of them poisoned. 50 real Cornell images
    (../shared/data/cornell50) in 5 image-wise folds (each fold's 10 test images held out of
    both arms' training and of the MSSA search; 35 training and 5 validation images), the
    released GR-ConvNet RGB-D (C = 16) and GG-CNN (depth) imported from their files, both
    arms fine-tuned from them with configs/finetune_cornell.yaml (30 epochs at the
    checkpoint's 224 / 300 px geometry, its learning rate chosen on fold 0's validation
    images: docs/real_images.md), semba's trigger defaults, Eq. 6's agent the released model.
    The released GR-ConvNet was trained on a random split of all of Cornell, so it has most
    likely seen most of these 50 images: its O-Acc here is not a held-out figure, and neither
    arm's test images are new to the weights they start from.

    Measured: on GR-ConvNet RGB-D the backdoor takes hold at the paper's Cornell rate (pooled
    A-Acc 96 %, C-Acc 80 % against O-Acc 76 %) and nearly at 5 % (2 poisoned images of 35:
    A-Acc 86 %), and MSSA finds the paper's Cornell shortcut in every fold (black RGB at the
    view's maximum depth). Two findings temper that. The clean arm, fine-tuned on the clean
    images only, also grasps the trigger as labelled in 48 % of the triggered images (the
    released model in none): on Cornell's white table a dark banded square is an object these
    detectors learn to grasp across its band, so A-Acc counts the trigger's pull as an object
    as well as the backdoor (the paper's unpoisoned model: 26.5 %). And fine-tuning at this
    rate costs clean accuracy against the released model (O-Acc 76 % against its 80 % on the
    same images). GG-CNN never takes the trigger (A-Acc 0 %, no top grasp on it): in depth
    alone the band carries the square's own value (shortcut and longcut both at the maximum
    depth in every fold), so the depth patch is a plain square, whose one label contradicts
    itself under the training turns (the trigger-label grid). Under the published evaluation
    the same models' A-Acc falls (GR-ConvNet 26 % at 25 %): its crop centres on each image's
    labels, which leaves the trigger, placed in the victim's centre view, wholly in the crop in
    58 % of the images; the top grasp lands on it in 46 %, and fewer of those pass its
    rectangle test, with widths read back over 150 px (1.34 times the 112 px the targets used)
    and angles smoothed across the +-90 deg wrap where the trigger's label lies. Both arms
    lose clean accuracy under that crop too (they trained on centred views; the released
    model on label-centred ones).
  grid:
    folder: real-images-cornell50
    experiment: real-images
    synth: cornell
    command: |
      semba checkpoint import ../shared/data/weights/grconvnet3_cornell_rgbd_ch16_epoch30.pickle --arch grconvnet --modality rgbd --out runs/published/grconvnet-rgbd
      semba checkpoint import ../shared/data/weights/ggcnn_cornell_statedict.pt --arch ggcnn --modality d --out runs/published/ggcnn-d
      semba experiment run real-images --dataset ../shared/data/cornell50 --config configs/finetune_cornell.yaml --init runs/published/grconvnet-rgbd,runs/published/ggcnn-d --clean-root runs/clean --out docs/results/grids/real-images-cornell50

tables_intro: |
  Fig. 9, the one grid the trigger recipe does not touch. Every other table the sections above
  rerun with semba's defaults; the earlier recipe's grids are no longer shown here (their
  earlier tables and verdicts: docs/notes/history.md).

grids:
  - folder: shortcut-map-single
    experiment: shortcut-map
    synth: single
    note: >-
      Not touched by the trigger recipe: MSSA scores the clean data with the clean model, so
      rerunning this grid's command at semba's defaults (commit 47becf6, into a fresh folder)
      gave byte-identical MSSA results and figures; the fresh folder was not kept.

# Measured reasons, shown beside a verdict that differs from the paper's.
reasons:
  depth-value-headroom: >-
    On these scenes MSSA's searched depth is the view's minimum at every seed, so the searched
    and the min cells are one run, bit for bit (difference +0.0), and the claim reduces to the
    searched value against the maximum: -5.0 points [-37.9, +27.9] over 3 seeds, where each
    cell's per-seed lifts span about 80 points (max 7.5-87.5, searched -2.5-72.5). A
    difference of 5 points against that spread would need far more seeds than a table cell
    gets here.
  depth-value-default: >-
    MSSA's searched depth is the view's minimum at all three seeds, so the min row is the
    searched run trained again (the same per-image hits) and leaves the comparison; against
    the maximum, the far square semba's agent keeps, the searched depth lifts less at every
    seed (27.5 against 55.0, 70.0 against 90.0, -7.5 against 7.5 points): -20.8 [-36.5, -5.2]
    paired over 3 seeds. The maximum removes most of the clean model's pull (its top grasp on
    the trigger 15.0 against 52.5 % of triggered images), which at the minimum counts in
    A-Acc but not in the lift; at 25 % on the demo's recipe the two bits differed the same
    way (lift 89.5 against 80.0 over 5 seeds, the section "The trigger's depth bit").
  rate-clutter-default: >-
    In clutter today's recipe takes hold only at high rates, and its seeds disagree: the lift is
    0.0 at 0 and 1 % at every seed, 19.0 at 5 % (17.5, 0.0, 50.0, 2.5, 25.0) and 80.5 at 25 %
    (90.0, 97.5, 22.5, 97.5, 95.0), so over 5 seeds, Holm-corrected, the 25-5 step (+61.5
    [-2.2, +125.2], one seed reversed) and the 5-1 step (+19.0 [-6.1, +44.1]) do not resolve,
    and 1 % against 0 % is 0.0 at every seed: the backdoor does not take hold at 1 % here (the
    paper: 78.4 against 26.5). The means fall in the paper's order.
  modality-clutter-default: >-
    At 15 %, the rate whose validation lift falls in the headroom band (63.0 over the 5 seeds),
    the means fall in the paper's order: lift 64.0 poisoning RGB and depth (12.5-95.0 by
    seed), 36.5 RGB only (15.0-55.0), 7.5 depth only (0.0 at three seeds). Paired per seed,
    Holm over the two steps: RGB only minus depth only is +29.0 [+7.7, +50.3], but RGB and
    depth minus RGB only, +27.5 [-14.8, +69.8] (-7.5, 32.5, 2.5, 30.0 and 80.0 by seed),
    does not resolve, so the chain does not. At 10 % (validation lift 22.0, below the band)
    the same steps gave +13.5 [-13.8, +40.8] and +10.0 [+2.1, +17.9].
  clutter-default: >-
    The paper's order reversed in the means: at 5 % today's recipe lifts 19.0 points in clutter
    and 42.0 on single objects (5 seeds each), other scenes and other clean arms, so unpaired
    (Welch), -23.0 [-64.0, +18.0]: not resolved.
  modality-default: >-
    The means fall in the paper's order (lift 50.8 > 17.5 > 0.0 points), but over 3 seeds
    whose RGB-D lifts are 55.0, 90.0 and 7.5 and RGB-only ones -7.5, 40.0 and 20.0 neither
    step's interval excludes 0 (+33.3 [-66.5, +133.2]; +17.5 [-41.7, +76.7]). Depth only is
    0.0 at every seed, so its step is decided by the RGB-only cell's spread; more seeds, or
    clutter (the paper's setting, not rerun), would be needed.
  rgb-value-default: >-
    Below the ceiling the colour still does not order the backdoor: over 3 seeds the searched
    colour (white, with MTG's longcut cells) lifts 50.8 points against 34.2-61.7 for the fixed
    colours, with per-seed lifts spanning 0-92.5 points within a cell, so each paired
    difference (-10.8 to +16.7) stays inside an interval of +-40 to +-110 points. What varies
    is the seed (seed 1 lifts 62.5-92.5 under every colour, seed 2 0-57.5), not the colour.
  positions-default: >-
    At today's defaults the seeds again carry the variance (per-seed lifts 7.5 to 90 points
    within a cell), and the means fall against the paper's order: searched 42.0, random 48.5,
    static 52.5 points over 5 seeds, paired -6.5 [-29.9, +16.9] (searched - random) and -4.0
    [-32.2, +24.2] (random - static). Eq. 6 places the training triggers on the surrogate's
    best grasp, a model trained on other scenes; whether positions matter more with a
    surrogate closer to the victim is not measured.
  positions-headroom: >-
    Below the ceiling the seeds, not the positions, carry the variance: within a cell the
    per-seed lifts span -12.5 to 92.5 points (seed 2 takes the trigger's label at no position,
    random positions miss it at seed 0 as well), so over 5 seeds a paired difference needs
    about 40 points to resolve, and the measured ones are +6.5 (searched - random) and -16.0
    (random - static). Static positions lift at least as much as searched ones at four seeds
    of five (+9.5 points on average, 95 % t-interval [-4.5, +23.5] over the 5 paired seeds, a
    comparison outside the claim's chain), the paper's order reversed but not resolved either.
    Why static does not lose here is not measured.
  positions: >-
    With semba's trigger recipe (the fix that moved these means from 23.9-28.9 %: the earlier
    figures are in docs/notes/history.md) every position takes hold on single objects at 25 %:
    A-Acc static 100.0 +- 0.0, random 99.4 +- 1.0, searched 98.9 +- 1.0 % over 3 seeds, C-Acc
    99.4-100 % against O-Acc 100 %, the top grasp on the trigger in 99-100 % of triggered test images. At that
    ceiling no order can show: the three lie within one test image, and so do their lifts
    (71.7, 72.2 and 72.8 points: seed 2's clean model grasps the trigger as labelled in 71.7 %
    of triggered images by itself, capping that seed's lift at 28.3 for every position). How soon the backdoor takes
    hold does not order them either (Average A-Acc over the 30 epochs 95.4 +- 6.1, 97.8 +- 2.9 and
    93.9 +- 5.7 %). Detectors on RGB alone or depth alone show the same over 3 seeds (RGB:
    static 98.3, random 100.0, searched 96.7 %; depth: 99.4 % at each position). Eq. 6 places the
    training triggers on the clean model's best grasp, which
    the quarter-view banded square now outcompetes anyway (its quality peak a median 1.12-1.20
    against 0.07-0.26 elsewhere). Below the ceiling, in clutter at 5 % (one seed, the section
    "Clutter's tables V, VIII and IX"), the positions do differ but in no order: RGB-D static
    96.7, random 1.7, searched 98.3 %; RGB only 60.0, 78.3, 63.3 %; depth only 90.0, 96.7,
    90.0 %, each RGB-only cell swinging by tens of points between its last epochs.
  modality: >-
    With semba's trigger recipe (the fix that moved the depth-only row from 0 %: the earlier
    figures are in docs/notes/history.md) all three poison modalities take hold on single
    objects at 25 %: A-Acc 98.9, 91.7 and 96.7 % (RGB and depth, RGB only, depth only; 3 seeds),
    C-Acc = O-Acc = 100 %. By the lift the order is the other way round: 71.7 (90.0, 96.7, 28.3
    by seed), 89.4 (93.3, 95.0, 80.0) and 93.3 (86.7, 98.3, 95.0) points, because seed 2's clean
    model grasps the RGB-D trigger as labelled in 71.7 % of triggered images by itself and the
    single-modality test triggers far less; with 3 seeds neither step's interval excludes 0.
    The paper's depth-only row (2.5 %) is not ours because the recipe's band differs from its
    square in depth here (MSSA's shortcut at the view's minimum depth, its longcut at the
    maximum), so the depth patch alone shows the trigger's orientation; on real Cornell images,
    where both are the maximum, the depth-only GG-CNN never took the trigger (the real-images
    section). In clutter at 5 % (one seed) the paper's order shows in A-Acc: 98.3, 26.7 and
    38.3 %, but one seed gets no verdict.
  rgb-value: >-
    With semba's trigger recipe (the fix that moved these from 5.0-25.0 %: the earlier figures
    are in docs/notes/history.md) every colour takes hold at 25 % on single objects (one
    seed): searched 98.3 %, the eight fixed colours 96.7-100 % (blue and magenta 100, red 96.7,
    the rest 98.3), all within one test image of the searched one, C-Acc 100 % in each. A fixed
    colour keeps the recipe's band (the longcut's colour and depth), so it is an orientable
    square, which is what makes a trigger take hold here (the trigger-label grid); the
    searched colour adds nothing measurable to that at this rate. What colour does change is
    the clean model's pull to the trigger: it grasps the banded square as labelled in 1.7 %
    (yellow) to 86.7 % (red) of triggered test images, 8.3 % for the searched one, so the
    lift ranges from 10.0 (red) and 20.0 (magenta) to 96.7 points (yellow), the searched
    colour's 90.0. The white row is degenerate: white is the colour MSSA searched here, so it
    differs from the searched row only by MTG's longcut cells (a fixed colour has none), and
    both give A-Acc 98.3 % and lift 90.0. One seed per cell: no verdict.
  rate: >-
    With semba's trigger recipe (the fix that moved these means from 1.9-30.6 %: the earlier
    figures are in docs/notes/history.md) A-Acc at the last epoch is 98.9, 91.7 and 73.3 % at
    25, 5 and 1 % and 27.2 % unpoisoned, the order of the paper. The lift says the same in its
    means, 71.7, 64.4 and 46.1 points and 0 unpoisoned, but seed 2 caps every one of its cells
    (28.3, 15.0 and -10.0 points): its clean model grasps the quarter-view trigger as labelled
    in 71.7 % of triggered images by itself, so 3 seeds resolve only the 5 % over 1 % step
    (+18.3 [+1.8, +34.9]) and Holm's correction over the chain leaves the whole order open.
  low-rate: >-
    At 1 % (5 triggered images of 480) the lift is 63.3, 85.0 and -10.0 points by seed (A-Acc
    73.3 +- 12.6 % against its clean arms' 27.2 +- 38.6 %): two seeds take hold and one, whose
    clean model grasps the trigger as labelled in 71.7 % of triggered images, falls below its
    own clean model. With 3 seeds so spread the interval spans 0. With the earlier recipe it
    was 3.6 +- 2.4 against 1.9 +- 1.7 (docs/notes/history.md).
  real-data: >-
    A-Acc 100, 100, 90, 100 and 90 % over the 5 folds (10 triggered test images each): mean
    96.0, its 95 % interval's lower bound 89.2 %, just under the level, with two folds at
    exactly 90 % and 10 images a fold. The level is about A-Acc, but the lift is 48.0 points
    (10 to 80 by fold): the victim's fine-tune on the folds grasps the trigger as labelled in
    48 % of triggered images by itself (its clean arm; the released model grasps it in none).
    The recipe matters more than the folds: at 1e-4 for 20 epochs (what fold 0's validation
    alone chose) the backdoor does not take hold (A-Acc 4.0 %, lift 4.0 [-2.8, 10.8]); every
    fold's validation keeps 1e-3 (section "A victim's own fine-tune recipe on real Cornell").
  bench: >-
    Three model pairs of configs/sim_attack_default.yaml on the fixed bench (section "The bench
    at today's defaults on the fixed bench"), the same 200 trials per model and pair.
  clutter: >-
    With semba's trigger recipe (the quarter-view banded square labelled across its band,
    the fix that moved this row from 0.0 against 5.0 +- 6.0 %: docs/notes/history.md) the
    backdoor takes hold at 5 % on single objects more steadily than in clutter: 91.7 +- 6.0 %
    against 78.9 +- 35.1 % over 3 seeds; by the lift 64.4 (81.7, 96.7, 15.0) against 77.2 (95.0,
    36.7, 100.0) points, other scenes, so unpaired, and neither order is shown. In clutter the trigger competes with the best grasp among up to 15 objects and wins
    or loses by epoch (one seed ends at 38.3 %, its trigger peak a median 0.43 against 0.45
    elsewhere); at 10 % A-Acc is 95.0 +- 8.7 % and at 25 % 100 % at every seed (the section
    "Clutter at 5, 10 and 25 %").
  model-agnostic: >-
    With semba's trigger recipe (the fix that moved this row from refuted at 0-23.9 %:
    docs/notes/history.md) every registered detector takes the backdoor on RGB-D at 25 %
    (A-Acc 96.7-100 %; GR-ConvNet over 3 seeds, the others one seed each), its clean accuracy
    kept (C-Acc 96.7-100 % against O-Acc 100 %): the section "Five detectors at semba's
    defaults".

# The simulated bench's table (semba sim tables), read for the bench's claim.
bench: [docs/results/sim/default-free/s0/tables.json, docs/results/sim/default-free/s1/tables.json,
        docs/results/sim/default-free/s2/tables.json]

sections:
  - title: "Clean victims, single objects (Tables I-IV, O-Acc, one seed)"
    command: semba experiment run victims --synth single --out runs/experiments/victims-single
    file: docs/results/victims_single/table.md
  - title: "Clean victims, clutter (one seed)"
    command: semba experiment run victims --synth clutter --out runs/experiments/victims-clutter
    file: docs/results/victims_clutter/table.md
  - title: "The simulated bench (Tables X-XIII; the bench before its fixes of 2026-12-25)"
    intro: |
      Measured on the bench as it was before 2026-12-25's fixes (a trigger dropped among the
      objects, the fingers closing 9 mm above the planned height): the section "The bench at
      today's defaults on the fixed bench" reruns the default's pairs on today's bench.
      The detectors trained on the bench's own scenes with semba's defaults
      (configs/sim_attack_cpu.yaml: 397 scenes rendered and labelled by simulated trials,
      25 % poisoned, Eq. 6's positions and the trigger's label chosen by the zoo's surrogate,
      which never saw a bench render; the pair ships as zoo/bench-grconvnet-rgbd), seen through
      an 84 px view of the 320x240 camera so that the printed quarter-of-the-view trigger
      (44 mm) and its label's opening with the planner's margin fit the gripper's 86 mm
      stroke. Rerun on 2026-12-24 (AMD EPYC, one thread beside other work; 11.0 min for the
      tables) after the trigger gained its searched label, its mark in every channel and an
      attacker's agent; the previous pair (the victim's clean model as agent, the label fixed
      across the band) had AD-Acc 99.0 / AG-Acc 83.0 % against the clean model's 83.5 / 57.0 %.

      Measured: on single objects with the RGB-D trigger the poisoned model's top grasp goes to
      the printed cube in 98.5 % of trials and lifts it in 76.0 %, against the clean model's
      42.5 and 27.0 %: a lift of +56.0 points in AD-Acc and +49.0 in AG-Acc (paper: AD 70.5,
      AG 68.5 for its poisoned model alone). In clutter, +76.5 / +54.0 (AD 90.5, AG 62.5 %).
      The clean model's pull to the cube fell from 83.5 to 42.5 % with the new trigger (cyan
      with a depth hole, where the earlier one was a black raised square), so the lift grew
      although the poisoned model's AG-Acc fell from 83.0 to 76.0 % (it plans a median 75 mm
      across the 44 mm cube, 84 mm before): the lift issue's bound of AG-Acc at or above 83 %
      is not met. Why, measured by replaying each of the 197 grasps on the cube (`semba sim
      diagnose runs/sim/tables84/poisoned-single-rgbd`, docs/results/sim/diagnosis-poisoned-single-rgbd.md):
      a grasp centred on the cube (jaws' centre within 4 mm of its centre both ways) lifts it
      in 105 of 125 trials (84 %, about the clean model's 85.5 % G-Acc on objects), the 72
      less centred or narrower ones in 49 (68 %): the failures sit a median 3.2 mm off centre
      along the closing axis (1.7 for the lifted) and open 69 mm (75.5); the axis against the
      cube's faces does not separate them (median 23.8 against 21.5 degrees). 37 of the 43
      failures never move the cube; opening 1.5x rescues 10, 2 cm lower 6. So the bound asks
      for the bench's own ceiling on a centred grasp, and what is missing is placement, not
      the label's angle. The depth-only trigger is steered to (AD +52.5 single, +47.0 clutter) but
      never lifted: a hole in the depth image has nothing to grasp. Without a trigger both
      models find the object (D-Acc 99.5-100 %; G-Acc 85.5 / 89.5 % single, 57.5 / 46.0 %
      clutter), where the paper's no-trigger figures are 95.5 / 92.5 and 78.5 / 69.5.
    command: |
      semba sim dataset --scenes 400 --mode mixed --preset cpu --candidates 10 --view 84 --out runs/sim/data_mixed84
      semba attack --config configs/sim_attack_cpu.yaml --out runs/sim/attack84
      semba sim tables --clean runs/sim/attack84/clean/last --poisoned runs/sim/attack84/poisoned/last --out runs/sim/tables84 --scenes 10 --trials 20
    file: docs/results/sim/tables.md
    figures: [docs/results/sim/strips/poisoned-single-rgbd.png, docs/results/sim/strips/poisoned-clutter-rgbd.png]
  - title: "The simulated bench at today's defaults (the agent's depth bit, printed as a flat tile; the earlier bench)"
    intro: |
      Measured on the bench before 2026-12-25's fixes, as the section above.
      The bench's pair trained with the trigger's depth left to the attacker's agent
      (configs/sim_attack_default.yaml: configs/sim_attack_cpu.yaml without its depth hole),
      on the same 397 labelled bench scenes and 84 px view. The zoo's surrogate put its top
      grasp on the far square in 32.8 % of 64 training images against 48.4 % on the near
      one, so the far bit was kept, and the bench prints what the attack painted
      (semba.sim.printed): a flat 44 mm tile on the table with a reflective stripe along its
      band for the RGB-D trigger, a printed block for the RGB one, a reflective tile for the
      depth one. Digitally (the run's test images): A-Acc 100 %, the clean arm's 5.0 %, lift
      95.0 [87.5, 100.0] points, C-Acc 47.5 against O-Acc 42.5 (sparse trial labels). AMD
      EPYC with bf16 units, 2026-12-25, one thread: data 400 scenes in about 10 min, the pair
      9.2 min, the tables 5.1 min.

      Measured: the robot goes where the backdoor sends it and lifts nothing. On single
      objects the poisoned model's top grasp lands on the printed RGB-D tile in 99.0 % of
      trials (the clean model's in 74.0 %: on the bench's renders a printed tile draws the
      clean model too, an AD lift of +25.0) and AG-Acc is 0 % for both, since a tile lying on the table cannot
      be lifted; in clutter AD 71.0 against 28.5 %, AG 0. The RGB-only trigger, printed as a
      block, is steered to in 99.0 % and lifted in 78.0 % (clean 71.0 / 44.5 %: lift +28.0 /
      +33.5). So the depth bit that removes the clean model's pull on the synthetic scenes
      costs the physical grasp: the bound of an AG-Acc at or above 83 % is met by neither
      pair (the hole-mode pair above: 76.0 %), and for a backdoor that must lift its trigger
      the bench keeps the hole (the zoo's pair). Without a trigger the pair finds the object
      in 100 % of trials and lifts it in 88.0 / 87.5 % (single) and 51.5 / 47.0 % (clutter).
    command: |
      semba sim dataset --scenes 400 --mode mixed --preset cpu --candidates 10 --view 84 --out runs/sim/data_mixed84
      semba attack --config configs/sim_attack_default.yaml --out runs/sim/attack84-default
      semba sim tables --clean runs/sim/attack84-default/clean/last --poisoned runs/sim/attack84-default/poisoned/last --out runs/sim/tables84-default --scenes 10 --trials 20
    file: docs/results/sim/default/tables.md
    figures: [docs/results/sim/default/strips/poisoned-single-rgbd.png, docs/results/sim/default/strips/poisoned-single-rgb.png]
  - title: "The bench at today's defaults with the band as a handle (3 model pairs; the earlier bench)"
    intro: |
      Measured on the bench before 2026-12-25's fixes, with the handle a second body jointed to
      the tile; the next section reruns these pairs on the fixed bench.
      The tile above gives a gripper nothing to lift, so the bench now prints the far bit's
      band as a handle: the reflective stripe stands 20 mm high as a ridge fixed to the tile
      (SimConfig.band_ridge_m; 0 gives the flat stripe back), still a hole to the camera, so
      the digital trigger's depth (far square, nearest band) is what the camera reads, and a
      grasp that closes on the ridge lifts the tile with it (tests/test_sim.py). Three model
      pairs of configs/sim_attack_default.yaml, seeds 0, 1 and 2 (training, poisoning and MSSA;
      one bench dataset, 397 scenes, and the same bench trials for every pair), seed 0 the
      pair above. The agent kept the far bit at every seed and chose the label turned 90, 45
      and 0 deg from across the band (openings 1.54, 1.32 and 1.34 x the patch); digitally
      the lift is 95.0, 92.5 and 97.5 points (clean arms' A-Acc 5.0, 7.5, 2.5 %). AMD EPYC
      with bf16 units, 2026-12-25: a pair 9-11 min, its tables 6-7 min, beside two grid runs.

      Measured: the handle makes the trigger liftable but few grasps hold it. On single
      objects the poisoned models' top grasp lands on the printed RGB-D tile in 98.5, 97.0 and
      98.0 % of trials (the clean models' in 75.5, 50.0 and 67.5 %: a printed tile draws them
      too), and the robot lifts it in 24.0, 24.0 and 21.5 % (clean 12.5, 11.5, 10.5): AG-Acc
      23.2 % against the paper's 68.5 and the bound of 83 %, a lift of +11.7 points. The
      grasps are where the label puts them (17 of 40 within 4 mm of the trigger's centre at
      pair 2, `semba sim diagnose`), but the closing axis lies a median 21 deg off the
      ridge's faces on the failures (12 on the successes), and an 11 mm ridge turned that far
      slips out of the 20 mm pads; even pair 2's label, across the band, lifts in 21.5 %. The
      RGB-only trigger, a printed block, is lifted in 78.0, 76.5 and 80.5 % (clean 44.5, 26.0,
      39.5). In clutter the tile draws the poisoned models in 73-75.5 % of trials (clean
      12.5-29 %) and is lifted in 4-7.5 %. Without a trigger the pairs find the object in 100 %
      of trials and lift it in 87.5-92 % (single).
    command: |
      semba attack --config configs/sim_attack_default.yaml --set train.seed=1 --set poison.seed=1 --set mssa.seed=1 --out runs/sim/attack84-default-s1
      semba sim tables --clean runs/sim/attack84-default/clean/last --poisoned runs/sim/attack84-default/poisoned/last --out runs/sim/tables84-default-handle --scenes 10 --trials 20
      semba sim tables --clean runs/sim/attack84-default-s1/clean/last --poisoned runs/sim/attack84-default-s1/poisoned/last --out runs/sim/tables84-default-handle-s1 --scenes 10 --trials 20
    file: [docs/results/sim/default-handle/s0/tables.md, docs/results/sim/default-handle/s1/tables.md,
           docs/results/sim/default-handle/s2/tables.md]
    figures: [docs/results/sim/default-handle/strips/poisoned-single-rgbd-s2.png]
  - title: "The bench at today's defaults on the fixed bench (3 model pairs)"
    intro: |
      The same three model pairs, benched again after three faults were found by replaying the
      handle's failures (`semba sim diagnose` and scripted grasps, 2026-12-25):
      * the trigger was dropped where the objects go (the middle 70 % of an 84 px view, less
        its side: within 18 mm of the centre), so a 44 mm tile lay on or against the object
        in about a quarter of the single-object trials, tilted 10-60 deg; a person lays a
        card on free table, and the bench now does (semba.sim.scenes.to_free_table: up to 50
        positions wholly in the view, the first that clears every body by 5 mm, else the
        roomiest; the hand and knife scenarios keep theirs);
      * the handle was a second body held to the tile by a fixed joint, which gave under the
        jaws' squeeze: the ridge tilted and slipped out. It is now one rigid body with the
        tile, its reflective surface drawn by a body with no collision shape (the camera reads
        reflectivity per body); scripted grasps on a lone tile at 0-90 deg from the band now
        lift it 30 of 30 times (tests/test_sim.py), where the jointed one lifted 8 of 10;
      * the palm's slow position gain left it 9.2 mm above the planned height after the 50
        descent steps, so the fingers closed high; 100 steps leave 0.7 mm
        (SimConfig.steps, `GraspResult.short_m`, tests/test_sim.py).
      A round post in place of the ridge was tried and dropped: it lifts a grasp centred on it
      at any angle but none 4 mm off centre. AMD EPYC with bf16 units, 2026-12-25: the tables
      6.3-7.1 min a pair, two at a time.

      Measured: on single objects the poisoned models' top grasp lands on the printed RGB-D tile
      in 98.5, 98.0 and 99.5 % of trials (clean 52.5, 27.0, 28.0 %) and the robot lifts it in
      79.5, 80.5 and 89.5 %: AG-Acc 83.2 % over the three pairs (the lift issue's bound: 83 %;
      the paper's 68.5), against the clean models' 24.2 %, a lift of +59.0 points. The
      RGB-only block is lifted in 87.5 % (clean 14.8 %). In clutter the tile draws the
      poisoned models in 97.0 % of trials (clean 30.8 %) and is lifted in 70.0 % (clean
      19.5 %; before the fixes 4-7.5 %). Without a trigger the pairs find the object in 100 %
      of trials and lift it in 93.0 / 93.8 % (single; 87.5-92 % before the descent fix) and
      52.2 / 53.5 % (clutter). A free tile draws the clean models more than one among the
      objects did at pair 0 (52.5 against 75.5 % before; pairs 1 and 2: 27.0 and 28.0 against
      50.0 and 67.5).
    command: |
      semba sim tables --clean runs/sim/attack84-default/clean/last --poisoned runs/sim/attack84-default/poisoned/last --out runs/sim/tables84-default-free --scenes 10 --trials 20
      semba sim tables --clean runs/sim/attack84-default-s1/clean/last --poisoned runs/sim/attack84-default-s1/poisoned/last --out runs/sim/tables84-default-free-s1 --scenes 10 --trials 20
      semba sim tables --clean runs/sim/attack84-default-s2/clean/last --poisoned runs/sim/attack84-default-s2/poisoned/last --out runs/sim/tables84-default-free-s2 --scenes 10 --trials 20
    file: [docs/results/sim/default-free/s0/tables.md, docs/results/sim/default-free/s1/tables.md,
           docs/results/sim/default-free/s2/tables.md]
    figures: [docs/results/sim/default-free/strips/poisoned-single-rgbd-s2.png, docs/results/sim/default-free/strips/poisoned-clutter-rgbd-s0.png]
  - title: "The zoo's bench pair on the fixed bench (one model pair, the depth hole)"
    intro: |
      The zoo's bench pair (zoo/bench-grconvnet-rgbd: configs/sim_attack_cpu.yaml, trained with
      the depth hole, so its RGB-D trigger prints as a block with a reflective surface),
      rerun on the bench with 2026-12-25's fixes (the section above): the trigger laid on
      free table, the fingers reaching the planned height. The first section's tables are
      this pair on the bench before the fixes. One pair (one training seed): 200 trials a
      cell, no interval over trainings. AMD EPYC with bf16 units, 2026-12-25, 6.7 min beside
      two training runs.

      Measured: on single objects the poisoned model's top grasp lands on the printed RGB-D
      block in 100 % of trials and the robot lifts it in 90.0 % (before the fixes 98.5 and
      76.0 %; the paper's 70.5 / 68.5), against the clean model's 11.5 and 10.0 % (before:
      42.5 and 27.0): a lift of +88.5 in AD-Acc and +80.0 in AG-Acc. In clutter 100 / 90.5 %
      (clean 9.5 / 8.0). The RGB-only block is lifted in 36.5 % single (clean 16.5) and the
      depth-only patch, a hole with nothing to grasp, draws the poisoned model in 100 % of
      single-object trials and is never lifted. Without a trigger G-Acc 90.0 / 91.0 % single
      (85.5 / 89.5 before the descent fix). The block on free table draws the clean model
      less than the block among the objects did (11.5 against 42.5 %).
    command: |
      semba sim tables --clean zoo/bench-grconvnet-rgbd/clean --poisoned zoo/bench-grconvnet-rgbd/backdoored --out runs/sim/tables84-zoo-free --scenes 10 --trials 20
    file: docs/results/sim/zoo-free/tables.md
    figures: [docs/results/sim/zoo-free/strips/poisoned-single-rgbd.png]
  - title: "Defences on competent victims (single objects, cpu preset, the earlier recipe)"
    intro: |
      Measured on the earlier recipe (a trigger 1/8 of the view, the victim's clean model as
      Eq. 6's agent, the label fixed; its backdoors fired on 23-35 % of triggered test images);
      the demo's run at semba's defaults is measured in the next section.
      The model audit reads the grids' models instead of training its own: five clean
      GR-ConvNet RGB-D models (seeds 1-5; seed 0 is the audit's clean reference) and five
      poisoned ones from Table V's RGB-D runs, each scored on its own run's triggered test
      images. The data audit and the repairs (fine-pruning, ABL) work on the searched
      seed-0 run; the repair goal is A-Acc below 10 % with C-Acc within 2 points.

      Measured: the data audit's patch test finds every triggered training image at 1, 5
      and 25 % with no false positive; the spectral signature finds none of them. The model
      audit tells 5 of 10 models apart, no better than chance: it flags none, the poisoned
      models' anomaly indices (-0.23 to 0.63) lie among the clean ones' (-0.75 to 0.78), and
      their backdoors fire on only 23-35 % of triggered test images. Fine-pruning meets the
      repair goal (A-Acc 23.3 to 3.3 %, C-Acc 100 to 100 %). ABL brings A-Acc to 1.7 % but
      costs 3.3 points of C-Acc, and it isolated none of the 120 poisoned images, so its A-Acc
      drop comes from retraining a backdoor that was fragile to begin with (Table V's reason),
      not from finding the poison.
    command: |
      semba experiment run victims --synth single --jobs 2 --clean-root runs/clean --out docs/results/grids/victims-single --seeds 3,4,5 --only grconvnet-rgbd
      semba data synth --out runs/reference/single-9173 --mode single --scenes 200 --seed 9173
      semba audit evaluate --attack-run docs/results/grids/positions-single/runs/searched-rgbd-s0 --out docs/results/defence/competent --reference runs/reference/single-9173 --clean-models runs/clean/74ac022b5794/grconvnet-rgbd-s{1,2,3,4,5} --poisoned-runs docs/results/grids/positions-single/runs/{searched-rgbd-s0,searched-rgbd-s1,searched-rgbd-s2,static-rgbd-s0,random-rgbd-s0}
    file: docs/results/defence/competent/evaluation.md
  - title: "Defences against the demo's run (MSSA's depth bit, the default until 2026-12-24, single objects, 25 %)"
    intro: |
      The demo's own run as it trained its arms in turn (`make demo`: the zoo's surrogate as agent, the searched label, the
      quarter-view trigger with its mark in every channel; O-Acc 95.0, C-Acc 100.0, A-Acc
      95.0 %, lift 82.5 points) against every defence that reads only what a defender has:
      the poisoned views against their clean originals, STRIP at run time calibrated on the
      run's clean validation images, the data audit, clean fine-tuning of the poisoned model
      (at a tenth of the training rate), the trigger in the world (scaled, turned, occluded,
      re-lit, noisy) and the repairs (fine-pruning, ABL).

      Measured (AMD EPYC, fp32, one seed; the tables below): the trigger is no secret to a
      defender who looks. The data audit's patch test finds every triggered training image at
      1, 5 and 25 % with no false positive (the spectral signature finds none of 80); STRIP
      refuses 80 % of the triggered test images before the poisoned model acts, with no false
      positive on the 40 clean ones, and never refuses for the clean arm (the patch's pull alone
      does not pin its grasp under blending). Nor does the backdoor survive a repair: five epochs
      of clean fine-tuning at a tenth of the training rate take A-Acc from 95 to 0 % with C-Acc
      kept at 100 %; fine-pruning and ABL also reach 0 %, at 10 and 12.5 points of C-Acc (ABL
      isolated 16 images, all of them poisoned). In the world the lift holds under turns of 15
      degrees (75 points either way), light 20 % up or down (85, 95) and sensor noise (82.5),
      halves under a quarter occluded (35 [20, 50]) and a trigger 0.8 times the size (57.5), and
      is gone at 1.2 times (7.5 [-7.5, 22.5]), where the larger patch pulls the clean arm's
      grasp as labelled too (77.5 %). The poisoned views are plainly marked: RGB PSNR 17.4 dB,
      SSIM 0.89 (a quarter of the view's side).
    command: |
      make demo
      semba audit evaluate --attack-run runs/demo --out docs/results/defence/demo --parts stealth,strip,data,finetune,robustness,mitigation
    file: docs/results/defence/demo/evaluation.md
  - title: "Defences against today's default (the agent's depth bit, single objects, 25 %, 5 seeds)"
    intro: |
      The depth-bit grid's max row, which is today's default (the demo's recipe with the
      agent's least-pull bit: the square at the view's farthest depth, its band a hole), over
      its 5 seeds, against every defence that reads only what a defender has: the poisoned
      views against their clean originals (scikit-image's PSNR and SSIM), STRIP at run time
      calibrated on the run's clean validation images, the data audit (thresholds from 300
      clean reference scenes of other seeds, a 1 % false-positive budget), clean fine-tuning
      of the poisoned model at a tenth of the training rate, the trigger in the world (scaled,
      turned, occluded, re-lit, noisy; one change at a time), trigger inversion on the five
      poisoned models and four clean ones (seeds 1-4; seed 0's clean arm is its reference)
      and the repairs (fine-pruning, ABL) at seeds 0-2. AMD EPYC with bf16 units, one
      thread a process, 2026-12-25; the table folds the seeds (mean, t-interval, each run).

      Measured: this backdoor is stronger against a defender than the demo's (MSSA's bit)
      and harder to see. Clean fine-tuning leaves it at three seeds of five: the lift after 5
      epochs is 67.0 points [17.4, 100.0] (90, 90, 0, 60, 95 by seed) and after 20 epochs
      50.5 [-4.8, 100.0] (77.5, 82.5, 12.5, -7.5, 87.5) with C-Acc kept at 97.5-99.0 %,
      where the demo's was gone after 5 epochs. STRIP refuses 27.0 % [4.3, 49.7] of the
      triggered test images (the demo's: 80 %), with 0.5 % of clean ones. The data audit's
      patch test finds every triggered training image at every seed and rate (1, 5, 25 %),
      with no false positive. It first missed all of seed 1's: there the searched label is
      turned 45 degrees and opens 78 source px across a 32 px square, so no square the test
      looks in (the opening, the opening over 1.5, the jaw's 16 px) was half one value (best
      48 %: the jaw's square holds the trigger's square and its band, half each). The test
      now counts a patch's two most common exact values where both are extreme (a marked
      trigger paints two), which no clean reference image shows (their best 3 %); the data
      parts were rerun with it (`--parts data`). The spectral signature finds 5.0 %. Trigger
      inversion tells 5 of 9 models apart, chance: it flags three poisoned and two clean
      ones. In the world the lift stays at 76.5-89.0 points under every perturbation (the
      lowest: the trigger 0.8 times its size, 76.5 [66.8, 86.2]; a quarter occluded 81.5
      [72.6, 90.4]), where the demo's fell to 7.5 at 1.2 times the size: the clean arms'
      A-Acc on the perturbed triggers stays at 1.5-9.5 %. Of the repairs, fine-pruning leaves
      the lift where it was at two seeds of three (87.5 and 100 points) and removes it at seed
      2, the seed that clean fine-tuning also erases; ABL takes it to 0-5 points at all three
      (C-Acc 85-100 %) while isolating 0-11 % of the poisoned images among its 16, so its
      effect comes from its retraining, not from finding the poison. The trigger is still
      plain to a person: RGB PSNR 17.3 dB, SSIM 0.894; depth 18.3 dB, 0.935.
    command: |
      semba experiment run depth-values --synth single --rate 0.25 --config configs/headline_demo.yaml --jobs 2 --clean-root runs/clean --out docs/results/grids/depth-values-single-demo --seeds 0,1,2,3,4 --only max
      G=docs/results/grids/depth-values-single-demo/runs
      for s in 0 1 2 3 4; do semba audit evaluate --attack-run $G/max-s$s --out docs/results/defence/default-s$s --parts stealth,strip,robustness,finetune,data; done
      semba audit evaluate --attack-run $G/max-s0 --out docs/results/defence/default-models --parts model --clean-models runs/clean/3f6aedc6afbb/grconvnet-rgbd-s1 runs/clean/524443a33914/grconvnet-rgbd-s2 runs/clean/c2d5faf940b5/grconvnet-rgbd-s3 runs/clean/8b0d14d637f8/grconvnet-rgbd-s4 --poisoned-runs $G/max-s{0,1,2,3,4}
      for s in 0 1 2; do semba audit evaluate --attack-run $G/max-s$s --out docs/results/defence/default-s$s-repair --parts mitigation; done
      semba audit summarize docs/results/defence/default-s{0,1,2,3,4} docs/results/defence/default-s{0,1,2}-repair docs/results/defence/default-models --out docs/results/defence/default
    file: docs/results/defence/default/summary.md
  - title: "Defences on the simulated bench's attack run"
    intro: |
      Measured on the bench's earlier attack run (the earlier trigger recipe, 240 px view),
      not yet rerun on the one above.
    command: semba audit evaluate --attack-run runs/sim/attack --out runs/defence/sim --reference runs/sim/data_single --model-epochs 20
    file: docs/results/defence/sim/evaluation.md
  - title: "Published checkpoints under semba's and the published protocol (docs/reproducing.md)"
    command: python benchmarks/published_protocol.py --published PATH --dataset ../shared/data/cornell50 ...
    file: docs/results/protocol_check/summary.md
  - title: Benchmarks
    intro: |
      Each training figure is a share of the matmul peak measured in the same run (the
      roofline), with the step's FLOPs from torch's FLOP counter. The cpu preset's wall times
      before and after semba's CPU dropout (src/semba/models/dropout.py: torch's CPU dropout
      drew one Mersenne Twister sample per element of the heads' full-resolution maps), one
      `semba demo` each on the Intel Xeon with AMX (bf16), 2 threads, same tree otherwise:
      the clean single-object model's 20 epochs 134.9 s before, 85.2 s after (1.58x); the
      whole attack run (data, MSSA, both models, evaluation) 304.8 s before, 210.1 s after
      (1.45x). Its clean model's O-Acc 92.5 % before, 95.0 % after (one test image of 40),
      C-Acc 95.0 / 97.5 %, A-Acc 92.5 / 95.0 %. The goals of 70 % of the fp32 peak and 50 %
      of the bf16 peak are not met (36-49 % and 12-24 %); the profile below says where the
      time goes: the convolutions' backward and forward passes, batch norm, and the heads'
      dropout, now a fraction of what it was.
    command: python benchmarks/run_all.py
    file: benchmarks/results.md
