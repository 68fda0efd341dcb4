#!/usr/bin/env bash
# The project's long experiments (Section V, beyond the paper, the defaults screen) as background
# sweeps that share one local Ray cluster, survive the shell, resume where they stopped, and hand
# their finished trials back to the repository.  See DEVELOPERS.md.
#
#   examples/long_sweeps.sh start     # seed the sweep folders from the committed results if they
#                                     # are new, freeze the code, run every sweep in the background
#   examples/long_sweeps.sh start combos margin   # only these sweeps (by folder): the cluster hands
#                                     # cores to the waiting trials of all its sweeps in no fixed
#                                     # order, so this is how the sweeps that decide the next step
#                                     # get the cores first
#   examples/long_sweeps.sh status    # the newest progress lines of each sweep (or of those named)
#   examples/long_sweeps.sh stop      # every running trial stops at a checkpoint; the cluster ends
#   examples/long_sweeps.sh stop screen   # only these sweeps stop; the cluster stays for the others
#   examples/long_sweeps.sh collect   # finished trials' small files → results/, tables → READMEs
#
# SWEEPS (default ~/sweeps): the sweep folders (each with .code, the sha of its frozen code),
# code/<sha>, logs/<folder>.log, and the cluster's temp dir ray/ and ray.log.
# RAY_PORT (default 6390): the cluster's port; only the cluster this script started is stopped.
# CORES (default: this machine's cores): the CPUs a cluster that start begins offers, so the trials
# running at once, e.g. 1 on 2 cores to keep one free for other work. More than the cores gains
# nothing (measured in DEVELOPERS.md). A cluster already up keeps its size: stop every sweep first.
# START_WAIT (default 15): seconds start waits before it looks for drivers that ended at once.
# ONLY (default: every trial): with start, run only the trials that match these patterns of
# `stlc sweep --only` (space-separated), e.g. ONLY='plant_avg_time/* */seed2' — the deciding trials
# of a sweep first; the others stay as they are until a start without ONLY.
set -euo pipefail
shopt -s inherit_errexit
repo=$(cd "$(dirname "$0")/.." && pwd)
sweeps=$(mkdir -p "${SWEEPS:-$HOME/sweeps}" && cd "${SWEEPS:-$HOME/sweeps}" && pwd)
python=$(command -v "${PYTHON:-$repo/.venv/bin/python}")
address=127.0.0.1:${RAY_PORT:-6390}
# sweep file (under examples/)                 folder           committed results (under examples/)
sweep_table=(
  "paper_section5/section5.toml                 s5               paper_section5/results"
  "paper_section5/beyond.toml                   beyond           paper_section5/results"
  "beyond_paper/archive/screen.toml             screen           beyond_paper/results"
  "beyond_paper/archive/combos.toml             combos           beyond_paper/results"
  "beyond_paper/archive/margin.toml             margin           beyond_paper/results"
  "beyond_paper/archive/margin_small.toml       margin_small     beyond_paper/results"
  "beyond_paper/archive/timing.toml             timing           beyond_paper/results"
  "beyond_paper/archive/stability.toml          stability        beyond_paper/results"
  "beyond_paper/archive/delayed.toml            delayed          beyond_paper/results"
  "beyond_paper/archive/bonus.toml              bonus            beyond_paper/results"
  "beyond_paper/archive/average.toml            average          beyond_paper/results"
  "beyond_paper/archive/bonus_time.toml         bonus_time       beyond_paper/results"
  "beyond_paper/archive/steady.toml             steady           beyond_paper/results"
  "beyond_paper/archive/confirm.toml            confirm          beyond_paper/results"
  "beyond_paper/checks.toml                     checks           beyond_paper/results"
  "beyond_paper/archive/discovery.toml          discovery        beyond_paper/results"
  "beyond_paper/archive/confirm_unmet.toml      confirm_unmet    beyond_paper/results"
  "beyond_paper/archive/discovery_sum.toml      discovery_sum    beyond_paper/results"
  "beyond_paper/archive/confirm_sum.toml        confirm_sum      beyond_paper/results"
  "beyond_paper/archive/discovery_bonus.toml    discovery_bonus  beyond_paper/results"
  "beyond_paper/archive/confirm_bonus.toml      confirm_bonus    beyond_paper/results"
  "beyond_paper/archive/floor.toml              floor            beyond_paper/results"
  "beyond_paper/archive/rescue.toml             rescue           beyond_paper/results"
  "beyond_paper/archive/confirm_nstep.toml      confirm_nstep    beyond_paper/results"
  "beyond_paper/archive/floor_nstep.toml        floor_nstep      beyond_paper/results"
  "beyond_paper/archive/pink.toml               pink             beyond_paper/results"
  "beyond_paper/confirm_pink.toml               confirm_pink     beyond_paper/results"
  "beyond_paper/archive/horizon_terminal.toml   horizon_terminal beyond_paper/results"
  "benchmark/bench.toml                         bench            benchmark/results"
  "minutes/levers.toml                          levers           minutes/results"
  "minutes/confirm_hidden128.toml               confirm_hidden128 minutes/results"
  "minutes/levers128.toml                       levers128        minutes/results"
  "benchmark/width_paired.toml                  width_paired     benchmark/probes/width_paired"
  "minutes/confirm_hidden256.toml               confirm_hidden256 minutes/results"
  "benchmark/warmup.toml                        warmup           benchmark/probes/warmup"
)
files=() dirs=() results=()   # the table's columns, index by index
for entry in "${sweep_table[@]}"; do
  read -r f d r <<<"$entry"
  files+=("$f") dirs+=("$d") results+=("$r")
done

ray_cli() { "$python" -m ray.scripts.scripts "$@"; }

frozen_code() {  # a sweep keeps the code it started with: <folder>/.code names its snapshot
  local dir=$1 sha code tmp
  if [ -s "$sweeps/$dir/.code" ]; then
    sha=$(cat "$sweeps/$dir/.code")
  elif [ -n "$(find "$sweeps/$dir" -name run.json -print -quit)" ]; then
    echo "$sweeps/$dir has trials but no .code: write the sha of the code they started from" \
      "into it (or HEAD's, to move them to today's code)" >&2
    return 1
  else
    sha=$(git -C "$repo" rev-parse --short HEAD)
    echo "$sha" >"$sweeps/$dir/.code"
  fi
  if ! git -C "$repo" cat-file -e "$sha^{commit}" 2>/dev/null; then
    echo "$sweeps/$dir/.code: '$sha' is not a commit of $repo" >&2
    return 1
  fi
  code=$sweeps/code/$sha
  if [ ! -d "$code" ]; then  # extracted whole or not at all: a half copy would be used for good
    mkdir -p "$sweeps/code"
    tmp=$(mktemp -d "$sweeps/code/.partial.XXXXXX")
    git -C "$repo" archive "$sha" stlc grammars examples specs | tar -x -C "$tmp"
    mv "$tmp" "$code"
  fi
  echo "$code"
}

driver_alive() {  # the sweep's own driver: its command line names the sweep folder
  pgrep -f -- "stlc.cli.main sweep .* --out $sweeps/$1 --resume" >/dev/null
}

running() {
  local dir
  for dir in "${dirs[@]}"; do if driver_alive "$dir"; then return 0; fi; done
  return 1
}

cluster_up() { timeout 20 "$python" -m ray.scripts.scripts status --address "$address" >/dev/null 2>&1; }

start_cluster() {  # this script's own cluster, on its own port and temp dir (ray stop would kill all)
  if cluster_up; then
    echo "ray: using the cluster already at $address"
    return 0
  fi
  local cores=${CORES:-}
  if [ -z "$cores" ]; then
    cores=$(cd "$repo" && "$python" -c "from stlc.training.threads import available_cores as a; print(a())")
  fi
  # Ray ≥ 2.5x starts clusters with token authentication: make this user's token (~/.ray/auth_token,
  # read by the cluster and by every driver of this user) unless there is one; older Rays lack the verb
  ray_cli get-auth-token --generate >/dev/null 2>&1 || true
  # exec, and the redirections on the whole subshell: no shell is left holding the caller's stdout
  (cd "$sweeps" && exec setsid nohup nice -n 10 "$python" -m ray.scripts.scripts start --head --block \
    --port "${address##*:}" --num-cpus "$cores" --include-dashboard=false --disable-usage-stats \
    --temp-dir "$sweeps/ray") >"$sweeps/ray.log" 2>&1 </dev/null &
  for _ in $(seq 90); do
    if cluster_up; then
      echo "ray: started a cluster at $address ($cores CPUs, nice 10; log $sweeps/ray.log)"
      return 0
    fi
    sleep 1
  done
  echo "ray: the cluster did not come up at $address; $sweeps/ray.log says:" >&2
  tail -n 20 "$sweeps/ray.log" >&2
  return 1
}

ours() {  # the `ray start --block` of this script's cluster (a cluster started otherwise: none)
  pgrep -f -- "ray.scripts.scripts start --head --block --port ${address##*:} .*--temp-dir $sweeps/ray"
}

stop_cluster() {  # only the one start_cluster began: its `ray start --block` shuts its node down
  local pid
  pid=$(ours | head -n 1 || true)
  [ -n "$pid" ] || return 0
  kill -TERM "$pid"
  for _ in $(seq 60); do ps -p "$pid" >/dev/null 2>&1 || return 0; sleep 1; done
  echo "ray: the cluster's 'ray start' ($pid) has not ended after 60 s" >&2
}

request_stop() {
  local dir
  for dir in "${dirs[@]}"; do
    if chosen "$dir" && [ -d "$sweeps/$dir" ]; then touch "$sweeps/$dir/.stop"; fi
  done
}

chosen_running() {
  local dir
  for dir in "${dirs[@]}"; do if chosen "$dir" && driver_alive "$dir"; then return 0; fi; done
  return 1
}

seed_from_results() {  # a new machine: the committed finished trials of sweep $1 count as finished
  local i=$1 new=.${dirs[$1]}.new code trials trial  # seeded whole or not at all (half would retrain)
  rm -rf "${sweeps:?}/$new" && mkdir -p "$sweeps/$new"
  code=$(frozen_code "$new")
  trials=$(cd "$sweeps" && PYTHONPATH=$code "$python" -m stlc.cli.main sweep \
    "$code/examples/${files[$i]}" --dry-run --out "$sweeps/$new")
  while read -r trial _; do   # this sweep's own trials only (two sweeps share a results folder)
    if [ -n "$trial" ] && [ -d "$repo/examples/${results[$i]}/$trial" ]; then
      mkdir -p "$sweeps/$new/$trial" && cp -r "$repo/examples/${results[$i]}/$trial/." "$sweeps/$new/$trial/"
    fi
  done <<<"$trials"
  mv "$sweeps/$new" "$sweeps/${dirs[$i]}"
}

chosen() {  # whether sweep folder $1 is among the command's arguments (none: every sweep)
  [ ${#only[@]} -eq 0 ] && return 0
  local want
  for want in ${only[@]+"${only[@]}"}; do [ "$want" = "$1" ] && return 0; done
  return 1
}

only=("${@:2}")
if [ "${1:-}" = collect ] && [ ${#only[@]} -gt 0 ]; then
  echo "collect takes no sweep names: it collects every sweep of the table" >&2; exit 2
fi
if [ "${1:-}" = start ] || [ "${1:-}" = stop ] || [ "${1:-}" = status ]; then
  for want in ${only[@]+"${only[@]}"}; do
    if [[ " ${dirs[*]} " != *" $want "* ]]; then
      echo "no sweep folder '$want'; the sweeps are: ${dirs[*]}" >&2; exit 2
    fi
  done
fi

case ${1:-} in
  start)
    if [ -n "${CORES:-}" ] && ! [[ $CORES =~ ^[1-9][0-9]*$ ]]; then
      echo "CORES must be a whole number of CPUs ≥ 1, got '$CORES'" >&2
      exit 2
    fi
    mkdir -p "$sweeps/logs"
    codes=()
    for i in "${!dirs[@]}"; do   # a sweep not named is left as it is (not frozen to today's code)
      chosen "${dirs[$i]}" || continue
      if [ ! -d "$sweeps/${dirs[$i]}" ]; then seed_from_results "$i"; fi
      codes[$i]=$(frozen_code "${dirs[$i]}")  # every sweep's code checked before anything starts
    done
    start_cluster
    # Every sweep's driver joins the one cluster, so that a sweep's last lone trial leaves no core
    # idle: Ray gives each free core to the next waiting trial of any sweep.
    for i in "${!dirs[@]}"; do
      chosen "${dirs[$i]}" || continue   # (an unnamed sweep has no frozen code in codes)
      file=${files[$i]} dir=${dirs[$i]} code=${codes[$i]} log=$sweeps/logs/${dirs[$i]}.log
      if driver_alive "$dir"; then echo "$file: already running"; continue; fi
      echo "=== $(date -u '+%F %T') $file from $code -> $sweeps/$dir" >>"$log"
      only_args=() patterns=()
      read -r -a patterns <<<"${ONLY:-}"   # (read: no glob expansion of the patterns)
      for pattern in ${patterns[@]+"${patterns[@]}"}; do only_args+=(--only "$pattern"); done
      (cd "$sweeps" && PYTHONPATH=$code exec setsid nohup nice -n 10 "$python" -m stlc.cli.main sweep \
        "$code/examples/$file" --out "$sweeps/$dir" --resume --address "$address" \
        ${only_args[@]+"${only_args[@]}"}) >>"$log" 2>&1 </dev/null &
      echo "$file: from $code; log $log"
    done
    sleep "${START_WAIT:-15}"   # then look for drivers that ended at once
    for i in "${!dirs[@]}"; do   # a driver that ended at once: finished, or a problem
      chosen "${dirs[$i]}" || continue
      if ! driver_alive "${dirs[$i]}"; then
        echo "${files[$i]}: its driver has ended:"; tail -n 2 "$sweeps/logs/${dirs[$i]}.log"
      fi
    done
    ;;
  status)
    for dir in "${dirs[@]}"; do
      chosen "$dir" && [ -f "$sweeps/logs/$dir.log" ] || continue
      if driver_alive "$dir"; then state=running; else state="not running"; fi
      echo "--- $dir ($state)"
      tail -n 3 "$sweeps/logs/$dir.log"
    done
    ;;
  stop)
    request_stop
    echo "stop requested; trials stop at their next episode boundary with a checkpoint"
    while chosen_running; do sleep 5; request_stop; done  # again: a driver still starting clears it
    if running; then echo "stopped ${only[*]-}; the cluster stays for the sweeps still running"; exit 0; fi
    stop_cluster
    echo "stopped"
    ;;
  collect)
    cd "$repo"
    for i in "${!dirs[@]}"; do
      if [ -d "$sweeps/${dirs[$i]}" ]; then
        "$python" -m stlc.cli.main sweep --collect "$sweeps/${dirs[$i]}" "examples/${results[$i]}"
      fi
    done
    "$python" examples/paper_section5/analyse.py examples/paper_section5/results --readme >/dev/null
    "$python" examples/beyond_paper/analyse.py examples/beyond_paper/results --readme >/dev/null
    git status --short examples
    ;;
  *) sed -n '2,20p' "$0"; exit 2 ;;
esac
