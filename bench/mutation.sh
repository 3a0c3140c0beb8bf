#!/usr/bin/env bash
# Mutation testing of the core modules with mutmut (run on demand, not in CI).
#
#   bench/mutation.sh                  # every module of [tool.mutmut] only_mutate, one at a time
#   bench/mutation.sh sim.clusters     # one module (dotted name under fleetwatch)
#   bench/mutation.sh 'runfolder.read.x_folder_version*'   # one function (mutmut's name)
#   MAX_CHILDREN=2 bench/mutation.sh   # more parallel workers (default 1: a shared machine)
#
# mutmut copies the tree into mutants/ (git-ignored), runs the selected tests once to
# learn which tests reach which function, then runs only those tests for each mutant.
# Results are cached in mutants/: a rerun only redoes mutants whose function or tests
# changed. See the survivors with `mutmut results` and one diff with `mutmut show NAME`.
set -euo pipefail
cd "$(dirname "$0")/.."

modules=("$@")
if [ ${#modules[@]} -eq 0 ]; then
    # Of runfolder.read only the format-version check is in the core set.
    modules=(information runfolder.metrics runfolder.recompute 'runfolder.read.x_folder_version*'
             experiments.store sim.clusters sim.dispatch planner.validate)
fi
for m in "${modules[@]}"; do
    pattern="fleetwatch.$m"
    [[ $m == *"*"* ]] || pattern="$pattern.*"
    echo "== $pattern"
    nice -n 10 mutmut run --max-children "${MAX_CHILDREN:-1}" "$pattern"
done
mutmut results
