# Snakemake 7 profile for a Slurm cluster: every job (one pwsim run, one
# table) becomes an sbatch job. Adjust the partition and limits to your site.
#   snakemake -s experiments/Snakefile --profile experiments/profiles/slurm
cluster: "sbatch --job-name=pwsim-{rule} --cpus-per-task={threads} --mem=4G --time=60 --output=slurm-%j.out"
jobs: 64
latency-wait: 60
restart-times: 1
keep-going: true
