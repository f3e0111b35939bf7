# Snakemake profile for a Slurm cluster (Snakemake 7's built-in executor):
#   snakemake --snakefile report/sweep/Snakefile --profile report/sweep/profiles/slurm
# Each shard is one sbatch job (-t runtime, --mem mem_mb, --cpus-per-task
# threads); set the partition (and account, if your site needs one).
slurm: true
jobs: 100
latency-wait: 60
default-resources:
  - slurm_partition=debug
  - runtime=60
  - mem_mb=4000
