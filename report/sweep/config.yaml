# The example sweep (run from the repository root): two bundled scenes,
# two particle-target scales, 31 frames each in 4 shards.
sbv: build/validate/sbv        # the sbv executable
out: sweep                     # everything goes under this folder
scenes:                        # name: glTF file
  flythrough: scenes/flythrough/flythrough.gltf
  explosion: scenes/explosion/explosion.gltf
methods: [spherical, spherical-article, planar, soft]   # empty: every method
metrics: [pixel, clipping, popping]                       # empty: every group
size: 128x128
frames: "1.5:2.1:0.02"         # START:END:STEP seconds
shards: 4                      # shards per scene and option set
# shard_frames: 8              # or: shards of at most this many frames
options:                       # the grid: one merged report per combination
  particle-scale: [1, 4]
thresholds: {}                 # scene: thresholds file, gated on the merged run
threads_per_job: 1
runtime_minutes: 60            # Slurm: per shard
mem_mb: 4000
