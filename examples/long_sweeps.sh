#!/usr/bin/env bash
# The project's long experiments (Section V, beyond the paper, the defaults screen) as background
# sweeps that share one local Ray cluster, survive the shell, resume where they stopped, and hand
# their finished trials back to the repository.  See DEVELOPERS.md.
#
#   examples/long_sweeps.sh start     # seed the sweep folders from the committed results if they
#                                     # are new, freeze the code, run every sweep in the background
#   examples/long_sweeps.sh status    # the newest progress lines
#   examples/long_sweeps.sh stop      # every running trial stops at a checkpoint
#   examples/long_sweeps.sh collect   # finished trials' small files → results/, tables → READMEs
#
# SWEEPS (default ~/sweeps) holds the sweep folders, the frozen code and chain.log.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
sweeps=${SWEEPS:-$HOME/sweeps}
python=${PYTHON:-$repo/.venv/bin/python}
ray=$(dirname "$python")/ray
# sweep file (under examples/)        folder   committed results (under examples/)
sweep_table=(
  "paper_section5/section5.toml        s5       paper_section5/results"
  "paper_section5/beyond.toml          beyond   paper_section5/results"
  "beyond_paper/screen.toml            screen   beyond_paper/results"
)

frozen_code() {  # a sweep keeps the code it started with: <folder>/.code names its snapshot
  local dir=$1 sha
  if [ -f "$sweeps/$dir/.code" ]; then sha=$(cat "$sweeps/$dir/.code"); else
    sha=$(git -C "$repo" rev-parse --short HEAD); echo "$sha" >"$sweeps/$dir/.code"; fi
  if [ ! -d "$sweeps/code/$sha" ]; then  # trials keep their code, whatever the work tree does
    mkdir -p "$sweeps/code/$sha"
    git -C "$repo" archive "$sha" stlc grammars examples specs | tar -x -C "$sweeps/code/$sha"
  fi
  echo "$sweeps/code/$sha"
}

running() { pgrep -f "stlc.cli.main sweep .*--out $sweeps/" >/dev/null; }

case ${1:-} in
  start)
    if running; then echo "a sweep is already running (examples/long_sweeps.sh status)"; exit 1; fi
    for entry in "${sweep_table[@]}"; do
      read -r file dir results <<<"$entry"
      if [ ! -d "$sweeps/$dir" ]; then  # a new machine: the committed finished trials count as finished
        mkdir -p "$sweeps/$dir"
        code=$(frozen_code "$dir")
        PYTHONPATH=$code "$python" -m stlc.cli.main sweep "$code/examples/$file" --dry-run --out "$sweeps/$dir" |
          while read -r trial _; do   # this sweep's own trials only (two sweeps share a results folder)
            if [ -d "$repo/examples/$results/$trial" ]; then
              mkdir -p "$sweeps/$dir/$trial" && cp -r "$repo/examples/$results/$trial/." "$sweeps/$dir/$trial/"
            fi
          done
      fi
    done
    # One local Ray cluster for all the sweeps, so that a sweep's last lone trial leaves no core
    # idle: every sweep's driver joins it, and Ray gives each free core to the next waiting trial.
    if ! "$ray" status >/dev/null 2>&1; then
      nice -n 10 "$ray" start --head --num-cpus "$(nproc)" --include-dashboard=false \
        --disable-usage-stats >"$sweeps/ray-start.log" 2>&1 && touch "$sweeps/.ray-ours"
    fi
    for entry in "${sweep_table[@]}"; do
      read -r file dir results <<<"$entry"
      code=$(frozen_code "$dir")
      (cd "$sweeps" && PYTHONPATH=$code setsid nohup nice -n 10 "$python" -m stlc.cli.main sweep \
        "$code/examples/$file" --out "$sweeps/$dir" --resume --address auto \
        >>"$sweeps/chain.log" 2>&1 </dev/null &)
      echo "$file: from $code"
    done
    echo "log: $sweeps/chain.log"
    ;;
  status) tail -n "${2:-6}" "$sweeps/chain.log"; running && echo "(running)" || echo "(not running)" ;;
  stop)
    for entry in "${sweep_table[@]}"; do
      read -r file dir results <<<"$entry"
      [ -d "$sweeps/$dir" ] && touch "$sweeps/$dir/.stop"
    done
    echo "stop requested; trials stop at their next episode boundary with a checkpoint"
    while running; do sleep 5; done
    if [ -f "$sweeps/.ray-ours" ]; then "$ray" stop >/dev/null 2>&1; rm -f "$sweeps/.ray-ours"; fi
    echo "stopped"
    ;;
  collect)
    cd "$repo"
    for entry in "${sweep_table[@]}"; do
      read -r file dir results <<<"$entry"
      [ -d "$sweeps/$dir" ] && "$python" -m stlc.cli.main sweep --collect "$sweeps/$dir" "examples/$results"
    done
    "$python" examples/paper_section5/analyse.py examples/paper_section5/results --readme >/dev/null
    "$python" examples/beyond_paper/analyse.py examples/beyond_paper/results --readme >/dev/null
    git status --short examples
    ;;
  *) sed -n '2,12p' "$0"; exit 2 ;;
esac
