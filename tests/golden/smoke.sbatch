#!/bin/bash
#SBATCH --job-name=wingbeat-smoke
#SBATCH --array=0-3
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=03:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --output=wingbeat-smoke-%A_%a.log
#SBATCH --partition=compute
#SBATCH --account=flight

# Progress is in the database: wingbeat sweep status --db URL
exec @PROGRAM@ worker --db 'postgres://wingbeat@db.example/sweeps' --sweep smoke --threads 8 --max-time 10500s
