# The bench's detector pair at semba's defaults for the trigger's depth (docs/results.md, "The
# simulated bench at today's defaults"): configs/sim_attack_cpu.yaml without its depth hole, so
# the trigger's depth takes the view's extreme values and the attacker's agent picks the bit
# (label_search.depth: least-pull). The bench prints what the attack painted
# (semba.sim.printed): the far bit as a flat tile with a reflective stripe along its band, the
# near bit as a reflective block.
preset: cpu
dataset: runs/sim/data_mixed84
format: jacquard
train: {crop_size: 84, input_size: 96}
poison: {rate: 0.25}
positions: searched
agent: zoo/agents/single-ggcnn2-rgbd
