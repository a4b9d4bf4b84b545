# docs/results.md, "The simulated bench": the detector the bench tests. GR-ConvNet RGB-D
# trained with the cpu preset's recipe on the bench's own scenes (`semba sim dataset
# --scenes 400 --mode mixed --preset cpu --candidates 10 --view 84 --out runs/sim/data_mixed84`:
# single objects and piles in turn, laid out in the detector's view and labelled by simulated
# trials, drawn apart from the bench's scenes), clean and SEMBA-poisoned at 25 % with semba's
# trigger recipe (a square with a band, a quarter of the view, labelled across the band with
# an opening 1.5x its side) and the depth-hole trigger (a reflective patch makes that physically).
# The view is an 84 px centre square of the bench camera's 320x240 (0.18 m of table at 0.65 m,
# as the synthetic scenes' 128 px views are 0.10-0.21 m), resized to 96 px: there the printed
# trigger is a 44 mm cube whose label opens 66 mm, 83 mm with the planner's margin, within the
# gripper's 86 mm stroke (semba.sim.bench refuses a trigger it cannot). Eq. 6's positions and
# the trigger's label come from a model the attacker owns, not the victim's clean arm: the zoo's
# surrogate (a GG-CNN2 trained on synthetic scenes of the attacker's own seeds, another domain
# than the bench's renders).
preset: cpu
dataset: runs/sim/data_mixed84
format: jacquard
train: {crop_size: 84, input_size: 96}
poison: {rate: 0.25, depth_mode: hole}
positions: searched
agent: zoo/agents/single-ggcnn2-rgbd
