#!/usr/bin/env bash
# The project's long experiments (Section V, beyond the paper, the defaults screen) as one
# background chain that survives the shell, resumes where it stopped, and hands its finished
# trials back to the repository.  See DEVELOPERS.md.
#
#   examples/long_sweeps.sh start     # seed the sweep folders from the committed results if they
#                                     # are new, freeze the code, run the chain in the background
#   examples/long_sweeps.sh status    # the newest progress lines
#   examples/long_sweeps.sh stop      # every running trial stops at a checkpoint
#   examples/long_sweeps.sh collect   # finished trials' small files → results/, tables → READMEs
#
# SWEEPS (default ~/sweeps) holds the sweep folders, the frozen code and chain.log.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
sweeps=${SWEEPS:-$HOME/sweeps}
python=${PYTHON:-$repo/.venv/bin/python}
# sweep file (under examples/)        folder   committed results (under examples/)
chain=(
  "paper_section5/section5.toml        s5       paper_section5/results"
  "paper_section5/beyond.toml          beyond   paper_section5/results"
  "beyond_paper/screen.toml            screen   beyond_paper/results"
)

run_chain() {  # the background part: each sweep in turn, from the frozen code
  local code=$1 file dir results
  export PYTHONPATH=$code
  cd "$sweeps"
  for entry in "${chain[@]}"; do
    read -r file dir results <<<"$entry"
    echo "=== $(date -u '+%F %T') $file -> $sweeps/$dir"
    nice -n 10 "$python" -m stlc.cli.main sweep "$code/examples/$file" --out "$sweeps/$dir" --resume || exit $?
  done
}

running() { pgrep -f "stlc.cli.main sweep .*--out $sweeps/" >/dev/null; }

case ${1:-} in
  start)
    if running; then echo "a sweep is already running (examples/long_sweeps.sh status)"; exit 1; fi
    sha=$(git -C "$repo" rev-parse --short HEAD)
    code=$sweeps/code/$sha
    if [ ! -d "$code" ]; then   # trials keep the code they started with, whatever the work tree does
      mkdir -p "$code"
      git -C "$repo" archive HEAD stlc grammars examples specs | tar -x -C "$code"
    fi
    for entry in "${chain[@]}"; do
      read -r file dir results <<<"$entry"
      if [ ! -d "$sweeps/$dir" ]; then  # a new machine: the committed finished trials count as finished
        mkdir -p "$sweeps/$dir"
        PYTHONPATH=$code "$python" -m stlc.cli.main sweep "$code/examples/$file" --dry-run --out "$sweeps/$dir" |
          while read -r trial _; do   # this sweep's own trials only (two sweeps share a results folder)
            if [ -d "$repo/examples/$results/$trial" ]; then
              mkdir -p "$sweeps/$dir/$trial" && cp -r "$repo/examples/$results/$trial/." "$sweeps/$dir/$trial/"
            fi
          done
      fi
    done
    (setsid nohup "$0" _chain "$code" >>"$sweeps/chain.log" 2>&1 </dev/null &)
    echo "started from $code; log: $sweeps/chain.log"
    ;;
  _chain) run_chain "$2" ;;
  status) tail -n "${2:-6}" "$sweeps/chain.log"; running && echo "(running)" || echo "(not running)" ;;
  stop)
    for entry in "${chain[@]}"; do
      read -r file dir results <<<"$entry"
      [ -d "$sweeps/$dir" ] && touch "$sweeps/$dir/.stop"
    done
    echo "stop requested; trials stop at their next episode boundary with a checkpoint"
    while running; do sleep 5; done
    echo "stopped"
    ;;
  collect)
    cd "$repo"
    for entry in "${chain[@]}"; do
      read -r file dir results <<<"$entry"
      [ -d "$sweeps/$dir" ] && "$python" -m stlc.cli.main sweep --collect "$sweeps/$dir" "examples/$results"
    done
    "$python" examples/paper_section5/analyse.py examples/paper_section5/results --readme >/dev/null
    "$python" examples/beyond_paper/analyse.py examples/beyond_paper/results --readme >/dev/null
    git status --short examples
    ;;
  *) sed -n '2,12p' "$0"; exit 2 ;;
esac
