#!/bin/bash
# One study over several nodes with MPI (docs/cluster.md): every sweep point's images are
# split over the ranks; rank 0 writes the results. Submit with: sbatch mpi_study.slurm
#SBATCH --job-name=stereobs
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1          # one rank per node ...
#SBATCH --cpus-per-task=32           # ... using all of its cores as threads
#SBATCH --mem=8G                     # per node: what one process needs (docs/cluster.md)
#SBATCH --time=12:00:00
#SBATCH --signal=TERM@300            # SIGTERM to every rank 5 minutes before the limit:
                                     # the run saves and stops after the round in progress
set -euo pipefail

STUDY=${STUDY:-examples/crosstalk_sweep.toml}
OUT=${OUT:-$HOME/studies/crosstalk}

if [[ -f "$OUT/results.json" ]] && grep -q '"complete": false' "$OUT/results.json"; then
  # A resubmitted job goes on where the last one stopped.
  srun --mpi=pmix build/apps/stereobs run --resume "$OUT" --threads "$SLURM_CPUS_PER_TASK"
else
  srun --mpi=pmix build/apps/stereobs run --config "$STUDY" --out "$OUT" \
    --threads "$SLURM_CPUS_PER_TASK"
fi
