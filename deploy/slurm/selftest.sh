#!/bin/bash
# Self-test of the Slurm recipe on this machine: a single-node Slurm cluster from Debian's
# packages, the array job of deploy/slurm/submit.sh with one pass cancelled mid-run
# (scancel --signal=TERM: it saves, requeues itself and resumes), the merge job after it, and
# the merged image checked bit for bit against the single-machine render.
#
#   deploy/slurm/selftest.sh            # the test (CI runs it; root, Debian, 2 CPUs)
#   deploy/slurm/selftest.sh --timing   # then the same render as N=1 and N=4 through Slurm, timed
#
# Everything it starts lives in its own folder under /tmp: munged with its own key and socket,
# slurmctld and slurmd with their own slurm.conf (SLURM_CONF) and ports, so it touches neither
# /etc/slurm nor /etc/munge nor a Slurm that already runs. It stops its daemons by process id on
# any exit (trap), and gives up after SELFTEST_LIMIT seconds (default 170) of its own.
# Environment: SKYPORT (default target/release/skyport, built if missing), SELFTEST_PORT (the
# controller's port, default 16817; slurmd uses the next), SELFTEST_KEEP=1 keeps the folder.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
here="$root/deploy/slurm"
timing=0
[ "${1:-}" = "--timing" ] && timing=1
limit=${SELFTEST_LIMIT:-170}
[ "$timing" = 1 ] && limit=${SELFTEST_LIMIT:-400}

say() { echo "selftest: $*"; }
fail() { echo "selftest: FAIL: $*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || fail "needs root (it installs packages and runs slurmd)"

# --- skyport (built before the clock starts) ---------------------------------------------------
SKYPORT=${SKYPORT:-$root/target/release/skyport}
if [ ! -x "$SKYPORT" ]; then
    say "building $SKYPORT"
    (cd "$root" && cargo build --release -q -p skyport-cli)
fi
export SKYPORT
scene="$root/../shared/scenes/box-room/scene-with-portals.xml"
[ -f "$scene" ] || fail "no $scene (../shared/scenes must be beside the repository)"

# --- the hard time limit: the rest runs under timeout(1), whose TERM the EXIT trap cleans up after
if [ -z "${SELFTEST_TIMED:-}" ]; then
    export SELFTEST_TIMED=1
    rc=0
    timeout --kill-after=20 "$limit" "$0" "$@" || rc=$?
    [ "$rc" = 124 ] && echo "selftest: FAIL: time limit of ${limit}s reached" >&2
    exit "$rc"
fi
start=$(date +%s)

# --- packages ------------------------------------------------------------------------------------
if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null \
    && command -v sbatch >/dev/null; then
    say "slurm-wlm and munge already installed: $(slurmctld -V)"
else
    say "installing slurm-wlm and munge with apt-get"
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get update -q >/tmp/skyport-selftest-apt.log 2>&1 \
        || ! apt-get install -y -q --no-install-recommends slurm-wlm munge >>/tmp/skyport-selftest-apt.log 2>&1; then
        tail -n 20 /tmp/skyport-selftest-apt.log >&2
        fail "apt-get could not install slurm-wlm and munge from Debian's packages (log: /tmp/skyport-selftest-apt.log); the Slurm self-test cannot run"
    fi
    command -v slurmctld >/dev/null || fail "apt-get ran but slurmctld is missing"
    say "installed in $(($(date +%s) - start)) s: $(slurmctld -V)"
fi

# --- the cluster ---------------------------------------------------------------------------------
dir=$(mktemp -d /tmp/skyport-slurm-selftest.XXXXXX)
pids=()
cleanup() {
    rc=$?
    trap - EXIT TERM INT
    set +e
    if [ ${#jobs_submitted[@]} -gt 0 ]; then # jobs still queued or running: cancel, let them end
        ids=$(IFS=,; echo "${jobs_submitted[*]}")
        if squeue -h -j "$ids" 2>/dev/null | grep -q .; then
            timeout 5 scancel --quiet "${jobs_submitted[@]}" 2>/dev/null
            for _ in $(seq 50); do squeue -h -j "$ids" 2>/dev/null | grep -q . || break; sleep 0.2; done
        fi
    fi
    for ((k = ${#pids[@]} - 1; k >= 0; k--)); do
        kill -TERM "${pids[k]}" 2>/dev/null
    done
    for p in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$p" 2>/dev/null
        wait "$p" 2>/dev/null
    done
    # slurmstepd and job processes outlive slurmd; ours are those that carry this SLURM_CONF.
    if [ -n "${SLURM_CONF:-}" ]; then
        for e in /proc/[0-9]*/environ; do
            p=${e#/proc/} p=${p%/environ}
            [ "$p" = $$ ] || [ "$p" = "$BASHPID" ] && continue
            if tr '\0' '\n' 2>/dev/null <"$e" | grep -qxF "SLURM_CONF=$SLURM_CONF"; then
                echo "selftest: stopping leftover process $p: $(tr '\0' ' ' </proc/"$p"/cmdline 2>/dev/null)" >&2
                kill -KILL "$p" 2>/dev/null
            fi
        done
    fi
    if [ "$rc" != 0 ]; then
        for f in "$dir"/log/*.log "$dir"/out*/logs/*.log; do
            [ -f "$f" ] && { echo "--- $f (last lines)"; tail -n 15 "$f"; }
        done >&2
        say "failed (exit $rc) after $(($(date +%s) - start)) s; daemons stopped; files in $dir"
    elif [ "${SELFTEST_KEEP:-0}" = 1 ]; then
        say "files kept in $dir"
    else
        rm -rf "$dir"
    fi
    exit "$rc"
}
jobs_submitted=()
trap cleanup EXIT
trap 'exit 124' TERM INT

mkdir -p "$dir"/{log,spool,state,munge}
host=$(hostname -s)
port=${SELFTEST_PORT:-16817}

# munge: its own key and socket.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 0400 "$dir/munge/munge.key"
chmod 0700 "$dir/munge"
munged -F --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
    --log-file="$dir/log/munged.log" 2>>"$dir/log/munged.log" &
pids+=($!)
for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done
munge -S "$dir/munge/munge.socket" -n | unmunge -S "$dir/munge/munge.socket" >/dev/null \
    || fail "munged does not answer on $dir/munge/munge.socket"

export SLURM_CONF="$dir/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=skyport-selftest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
KillWait=10
MinJobAge=600
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=selftest Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -D -i -f "$SLURM_CONF" >>"$dir/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >>"$dir/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null || fail "a daemon (pid $p) exited at start-up"; done
    sleep 0.2
done
[ "$state" = idle ] || fail "node $host is '$state', not idle"
say "cluster up in $dir: munged, slurmctld (port $port), slurmd; node $host idle, $(sinfo -h -o '%c CPUs, partition %P')"

# --- helpers -------------------------------------------------------------------------------------
field() { scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1; }
# Waits until every job (ids, array ids expand to their tasks) has left PENDING/RUNNING/...
wait_done() {
    while squeue -h -j "$(IFS=,; echo "$*")" -o %i 2>/dev/null | grep -q .; do sleep 0.5; done
}
report() { # job id: one line per job / array task
    scontrol -o show job "$1" | while read -r line; do
        get() { tr ' ' '\n' <<<"$line" | sed -n "s/^$1=//p" | head -n 1; }
        id=$(get JobId) a=$(get ArrayJobId) t=$(get ArrayTaskId)
        name=$(get JobName)
        [ -n "$a" ] && name="$name ${a}_$t"
        printf '  job %-5s %-22s state %-10s exit %-5s restarts %s run time %s\n' \
            "$id" "$name" "$(get JobState)" "$(get ExitCode)" "$(get Restarts)" "$(get RunTime)"
    done
}

w=160 h=120 spp=64
opts=(--width "$w" --height "$h" --seed 0)

# --- the single-machine reference ----------------------------------------------------------------
"$SKYPORT" render "$scene" "${opts[@]}" --spp "$spp" --threads 2 --quiet -o "$dir/single.exr" \
    >"$dir/log/single.log" 2>&1 || fail "reference render failed: $(tail -n 3 "$dir/log/single.log")"
say "reference: $w x $h, $spp spp, one process: $dir/single.exr"

# --- the array job with one pass cancelled mid-run, then the merge -------------------------------
n=4
out="$dir/out"
sub=$("$here/submit.sh" "$scene" "$spp" "$n" "$out" "${opts[@]}") || fail "submit.sh failed: $sub"
passes=$(sed -n 's/^passes //p' <<<"$sub") merge=$(sed -n 's/^merge //p' <<<"$sub")
jobs_submitted+=("$passes" "$merge")
say "submitted: passes job $passes (array 1-$n, --requeue), merge job $merge (afterok:$passes)"

# Pass 1 gets SIGTERM once it renders: scancel --signal=TERM signals the job's steps, skyport
# saves and exits 130, the batch script requeues the task, the rerun resumes the checkpoint.
victim="${passes}_1"
for _ in $(seq 600); do
    grep -q "^pass 1/$n: samples" "$out/logs/pass-1.log" 2>/dev/null && break
    sleep 0.05
done
grep -q "^pass 1/$n: samples" "$out/logs/pass-1.log" || fail "pass 1 did not start rendering"
sleep 0.5
id1=$(field "$victim" JobId)
say "pass 1 renders (job $id1, $(field "$victim" JobState)): scancel --signal=TERM $id1"
# Slurm 22.05 delivers the signal but may answer "Job can not be altered now, try again later"
# for a task of an array with tasks pending, and scancel then retries every few seconds, which
# would TERM the resumed run too; 2 s bound it (its first try is the one that signals).
timeout 2 scancel --signal=TERM "$id1" 2>&1 | sed 's/^/  | /' || true

# Slurm holds a requeued job for about two minutes (Reason=BeginTime); make it eligible now.
for _ in $(seq 200); do
    [ "$(field "$id1" JobState)" = PENDING ] && [ "$(field "$id1" Restarts)" = 1 ] && break
    sleep 0.1
done
[ "$(field "$id1" JobState)" = PENDING ] || fail "pass 1 was not requeued: $(field "$id1" JobState), Restarts=$(field "$id1" Restarts)"
say "pass 1 requeued itself: $(field "$id1" JobState), Reason=$(field "$id1" Reason), eligible $(field "$id1" EligibleTime), Restarts=$(field "$id1" Restarts); scontrol update StartTime=now"
scontrol update JobId="$id1" StartTime=now

wait_done "$passes" "$merge"
say "jobs finished after $(($(date +%s) - start)) s:"
report "$passes"
report "$merge"

# --- checks --------------------------------------------------------------------------------------
for ((i = 1; i <= n; i++)); do
    s=$(field "${passes}_$i" JobState)
    [ "$s" = COMPLETED ] || fail "pass $i ended $s"
done
[ "$(field "$merge" JobState)" = COMPLETED ] || fail "merge job ended $(field "$merge" JobState)"
[ "$(field "$victim" Restarts)" = 1 ] || fail "pass 1 was not requeued (Restarts=$(field "$victim" Restarts))"
log1="$out/logs/pass-1.log"
grep -q "interrupted: .* spp per pixel of .* written" "$log1" || fail "pass 1 was not interrupted mid-run"
grep -q "requeueing to resume" "$log1" || fail "pass 1 did not requeue itself"
grep -q "^resuming .*pass-1.exr.state" "$log1" || fail "pass 1 did not resume its checkpoint"
say "pass 1 log (interrupted run, then the resumed one):"
grep -E "^(pass 1/|interrupted|resuming|wrote|checkpoint)" "$log1" | sed 's/^/  | /'
say "merge log:"
grep -E "^merged|^merge" "$out/logs/merge.log" | sed 's/^/  | /'
say "comparison of the merged image with the single-machine render:"
"$SKYPORT" compare --exact "$out/final.exr" "$dir/single.exr" | sed 's/^/  | /'
[ "${PIPESTATUS[0]}" = 0 ] || fail "merged image differs from the single-machine render"
say "merged $n passes (one of them TERM'd, requeued and resumed) == single render, bit for bit"

# --- timing: the same render as 1 pass and as 4 passes ---------------------------------------------
if [ "$timing" = 1 ]; then
    # "N:threads per pass": one pass on one core, one pass on both, four passes of one thread.
    for run in 1:1 1:2 4:1; do
        n=${run%:*} cpus=${run#*:}
        out="$dir/timing-$n-$cpus"
        t0=$(date +%s.%N)
        sub=$(CPUS_PER_TASK=$cpus "$here/submit.sh" "$scene" "$spp" "$n" "$out" "${opts[@]}")
        passes=$(sed -n 's/^passes //p' <<<"$sub") merge=$(sed -n 's/^merge //p' <<<"$sub")
        jobs_submitted+=("$passes" "$merge")
        wait_done "$passes" "$merge"
        t1=$(date +%s.%N)
        [ "$(field "$merge" JobState)" = COMPLETED ] || fail "timing run N=$n: merge $(field "$merge" JobState)"
        "$SKYPORT" compare --exact "$out/final.exr" "$dir/single.exr" >/dev/null || fail "timing run N=$n differs"
        render=$(sed -n 's/^rendered in \([0-9.]*\) s.*/\1/p' "$out"/logs/pass-*.log | paste -sd+ -)
        say "timing: N=$n, $cpus thread(s) per pass, 2 CPUs: submit to merged $(awk "BEGIN{printf \"%.1f\", $t1 - $t0}") s (skyport's render times: $render s), bit-identical; jobs $passes, $merge"
    done
fi

say "PASS in $(($(date +%s) - start)) s"
