#!/usr/bin/env bash
# Stands up a one-node Slurm cluster on loopback (slurm-wlm + munge from Debian), runs the tiny
# sweep through Snakemake's Slurm executor, and checks that it produces the same run artefacts
# as `dragnet sweep`. Needs root (apt, daemons). Usage: bash pipeline/slurm-local.sh
# Result of the last run: data/validation/slurm-local.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

apt-get install -y -qq --no-install-recommends slurm-wlm munge > /dev/null
venv=.ci/venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check snakemake==9.27.1 \
  snakemake-executor-plugin-slurm==2.8.0 pyarrow
cargo build --release --quiet
bin=$root/target/release/dragnet

# munge key and daemon
mkdir -p /etc/munge /var/log/munge /run/munge /var/lib/munge
[ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
chown -R munge:munge /etc/munge /var/log/munge /run/munge /var/lib/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
pgrep -x munged > /dev/null || su -s /bin/sh munge -c "munged" || munged --force

# one node, this host, on loopback. The Slurm plugin clears SLURM_* in jobs, so the config
# must sit at /etc/slurm/slurm.conf (where Debian's slurm-wlm reads it).
host=$(hostname -s)
cores=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=dragnet
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cores RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
pkill -x slurmctld 2> /dev/null || true
pkill -x slurmd 2> /dev/null || true
sleep 1
slurmctld
slurmd
stop() {
  kill "$(cat /run/slurmd.pid 2> /dev/null)" 2> /dev/null || true
  kill "$(cat /run/slurmctld.pid 2> /dev/null)" 2> /dev/null || true
}
trap stop EXIT
for _ in $(seq 30); do sinfo -h -o %T 2> /dev/null | grep -qE "idle|mixed" && break; sleep 1; done
sinfo

tmp=$(mktemp -d)
start=$(date +%s)
"$venv/bin/snakemake" -s pipeline/Snakefile --executor slurm --jobs 4 \
  --slurm-no-account --slurm-status-command squeue \
  --default-resources slurm_partition=debug runtime=30 mem_mb=500 \
  --config sweep=pipeline/tiny.toml dragnet="$bin" store="$tmp/store" out="$tmp/sm" \
  > "$tmp/slurm.log" 2>&1 || { tail -50 "$tmp/slurm.log"; exit 1; }
wall=$(( $(date +%s) - start ))
"$bin" sweep pipeline/tiny.toml --store "$tmp/sw-store" --out "$tmp/sw-out" 2> /dev/null
"$venv/bin/python" tests/compare_sweeps.py "$tmp/sm" "$tmp/sw-out/study.csv"
echo "slurm executor: tiny sweep in ${wall} s on a one-node loopback cluster ($cores CPUs)"
