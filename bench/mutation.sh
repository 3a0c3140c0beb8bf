#!/usr/bin/env bash
# Mutation testing of the core modules with mutmut (run on demand, not in CI).
#
#   bench/mutation.sh                  # every module of [tool.mutmut] only_mutate, one at a time
#   bench/mutation.sh sim.clusters     # one module (dotted name under fleetwatch)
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
    modules=(information runfolder.metrics runfolder.recompute runfolder.read experiments.store
             sim.clusters sim.dispatch planner.validate)
fi
for m in "${modules[@]}"; do
    echo "== fleetwatch.$m"
    nice -n 10 mutmut run --max-children "${MAX_CHILDREN:-1}" "fleetwatch.$m.*"
done
mutmut results
