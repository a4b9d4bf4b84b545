# Seconds: the CI-sized attack.
preset: smoke
dataset: synth
synth: {mode: clutter, scenes: 24, seed: 0}
poison: {rate: 0.25}
