#!/usr/bin/env bash
# CI (issue 15 item 4): the sharded campaign on a real Slurm. Installs Debian's Slurm and
# Munge, starts Munge, a single-node controller and a node daemon on localhost by hand (no
# systemd), submits a small campaign in 3 shards with scripts/slurm/submit.sh (an array job,
# then the merge job with --dependency=afterok), waits for it, and checks that the merged
# metrics.csv is byte for byte the unsharded run's (and report.md but for its wall-time line).
# Everything it starts it stops; the logs of the daemons and jobs are printed on failure.
#
# Run as root on Debian 12 from anywhere (the repository root is found from this file);
# BLENDCHAIR_BIN overrides the binary (default: target/debug/blendchair, which the README's
# `cargo test` builds; built here with `cargo test --no-run` if missing).
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
t_start=$(date +%s)
step() { echo "[slurm-ci $(($(date +%s) - t_start)) s] $*"; }

# --- packages -------------------------------------------------------------------------------
need=()
for pkg in slurm-wlm munge; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  step "installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

bin=${BLENDCHAIR_BIN:-target/debug/blendchair}
if [ ! -x "$bin" ]; then
  step "building $bin"
  cargo test --test it --no-run >/dev/null
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

# --- daemons --------------------------------------------------------------------------------
tmp=$(mktemp -d /tmp/blendchair-slurm-ci.XXXXXX)
chmod 755 "$tmp"
started_munged=""
# Steps of another Slurm on this machine (none on a CI machine) are left alone.
steps_before=$(pgrep -x slurmstepd | tr '\n' ' ' || true)
# Whether a process runs (a zombie no one reaps, as a daemon's can be in a container, does not).
alive() { [ -r "/proc/$1/stat" ] && ! grep -q '^[0-9]* (.*) Z' "/proc/$1/stat"; }
cleanup() {
  local rc=$?
  set +e
  if [ "$rc" -ne 0 ]; then
    echo "=== slurm-ci failed (exit $rc); logs ==="
    for f in "$tmp"/slurmctld.log "$tmp"/slurmd.log /var/log/munge/munged.log "$tmp"/out/logs/*; do
      [ -f "$f" ] && { echo "--- $f"; tail -n 60 "$f"; }
    done
    [ -f "$tmp/out/jobs" ] && for j in $(cat "$tmp/out/jobs"); do
      SLURM_CONF="$tmp/slurm.conf" scontrol show job "$j" 2>/dev/null
    done
  fi
  # Cancel what is left, give the steps time to end, then stop the daemons (waiting for
  # them) and any step they left behind.
  if [ -f "$tmp/out/jobs" ]; then
    SLURM_CONF="$tmp/slurm.conf" scancel $(cat "$tmp/out/jobs") 2>/dev/null
    for _ in $(seq 20); do
      [ -z "$(SLURM_CONF="$tmp/slurm.conf" squeue -h 2>/dev/null)" ] && break
      sleep 1
    done
  fi
  for pidfile in "$tmp/slurmd.pid" "$tmp/slurmctld.pid"; do
    [ -s "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    kill "$pid" 2>/dev/null
    for _ in $(seq 20); do
      alive "$pid" || break
      sleep 0.5
    done
    kill -9 "$pid" 2>/dev/null
  done
  for pid in $(pgrep -x slurmstepd); do
    case " $steps_before " in
      *" $pid "*) ;;
      *) kill -9 "$pid" 2>/dev/null ;;
    esac
  done
  if [ -n "$started_munged" ] && [ -s /run/munge/munged.pid ]; then
    kill "$(cat /run/munge/munged.pid)" 2>/dev/null
  fi
  sleep 1
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT

# Munge: the key the package made (or a new one), the daemon as the munge user.
if [ ! -s /etc/munge/munge.key ]; then
  mungekey --create --keyfile=/etc/munge/munge.key
  chown munge:munge /etc/munge/munge.key
  chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  step "starting munged"
  runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/munged.pid \
    --log-file=/var/log/munge/munged.log --force
  started_munged=1
  for _ in $(seq 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    sleep 0.2
  done
  munge -n | unmunge >/dev/null
fi

# A single node on localhost: 2 CPUs (config_overrides: whatever the hardware), no
# accounting, no cgroups, state and spool in the temporary folder.
mkdir -p "$tmp/state" "$tmp/spool"
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=blendchair-ci
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=ci Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
step "starting slurmctld and slurmd"
slurmctld -i
slurmd -N localhost
for _ in $(seq 60); do
  state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
  case $state in
    idle*) break ;;
    down* | drain*) scontrol update nodename=localhost state=resume 2>/dev/null || true ;;
  esac
  sleep 0.5
done
state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
case $state in
  idle*) step "node localhost is $state" ;;
  *) echo "the node never became idle (state '$state')" >&2; exit 1 ;;
esac

# --- the campaign, unsharded and on Slurm ---------------------------------------------------
# Every set (main, C1, tuning with two candidates per blender, judging, learning curve) of
# one scene, 4 s episodes.
flags=(--scenes scenes/wall_right.ron --blend variance distance --users cooperative
  --starts 1 --sweep-starts 1 --judge-starts 1 --sigma-multipliers 1 2 --gains 1 2
  --c1-starts 1 --c1-seeds 1 --product-starts 0 --curve-per-scene 1 --curve-subsets 1
  --curve-users hard-left@exit --curve-starts 1 --doorway truth --timeout 4 --seed 5)
out=$tmp/out
# The unsharded run writes where the merge will (the report's re-run commands name --out),
# then moves aside.
step "unsharded run"
t0=$(date +%s)
"$bin" evaluate "${flags[@]}" --out "$out/merged" >"$tmp/unsharded.log" 2>&1 ||
  { cat "$tmp/unsharded.log"; exit 1; }
step "unsharded run took $(($(date +%s) - t0)) s"
mv "$out/merged" "$tmp/whole"
t0=$(date +%s)
scripts/slurm/submit.sh -n 3 -c 1 -o "$out" -b "$bin" -- "${flags[@]}"
read -r array merge <"$out/jobs"
deadline=$(($(date +%s) + ${SLURM_CI_TIMEOUT:-300}))
while :; do
  job_state=$(scontrol show job "$merge" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n1)
  case $job_state in
    COMPLETED) break ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
      echo "merge job $merge ended $job_state" >&2
      exit 1 ;;
    "")
      # The record is gone (older than MinJobAge): the manifest says whether it finished.
      [ -f "$out/merged/manifest.json" ] && break
      echo "merge job $merge is unknown to slurmctld and wrote no manifest" >&2
      exit 1 ;;
  esac
  if [ "$(date +%s)" -gt "$deadline" ]; then
    echo "timed out waiting for merge job $merge (state $job_state)" >&2
    squeue || true
    exit 1
  fi
  sleep 2
done
step "array job $array and merge job $merge took $(($(date +%s) - t0)) s"

# --- the same result ------------------------------------------------------------------------
cmp "$tmp/whole/metrics.csv" "$out/merged/metrics.csv"
# report.md: equal but for its third line (the wall time).
if ! diff <(sed 3d "$tmp/whole/report.md") <(sed 3d "$out/merged/report.md"); then
  echo "report.md differs beyond its wall-time line" >&2
  exit 1
fi
rows=$(($(wc -l <"$out/merged/metrics.csv") - 1))
step "OK: the 3 Slurm shards merged equal the unsharded run ($rows rows of metrics.csv; report.md but its wall-time line)"
