#!/usr/bin/env bash
# Behaviour-identity harness: run a fixed set of small workloads of CHECKOUT into OUTDIR.
#
# Usage: bash benchmarks/identity/workloads.sh CHECKOUT OUTDIR [WORKLOAD ...]
#   CHECKOUT  a checkout of this repository (any commit: its sbo/twin/alip/aircraft are imported)
#   OUTDIR    must not exist or be empty
#   WORKLOAD  optional names: run only those (default: all; see README.md for the list)
# Python: $PY, else CHECKOUT/.venv/bin/python, else python3.
# Then: python benchmarks/identity/compare.py OUTDIR_BEFORE OUTDIR_AFTER (README.md).
set -u
if [ $# -lt 2 ]; then echo "usage: $0 CHECKOUT OUTDIR [WORKLOAD ...]" >&2; exit 2; fi
CK=$(cd "$1" && pwd) || exit 2
OUT=$2; shift 2
ONLY=" $* "
H=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)   # the harness: this script's own directory

WORKLOADS=" twin_nominal twin_aero twin_wind_turb twin_rigid opt_surrogate opt_ensemble opt_sobol
  opt_botorch opt_aero_w1 opt_resume_1 opt_resume_2 opt_branin opt_landinglike opt_callable
  opt_command api_driver mc_moderate mc_severe_w1 opt_robust studies_smoke "
for w in "$@"; do
  if [[ "$WORKLOADS" != *[[:space:]]"$w"[[:space:]]* ]]; then
    echo "unknown workload: $w (known: $(echo $WORKLOADS))" >&2; exit 2
  fi
done

if [ -z "${PY:-}" ]; then
  PY="$CK/.venv/bin/python"
  [ -x "$PY" ] || PY=python3
fi
PY_ABS=$(command -v "$PY") || { echo "ERROR: python not found: $PY" >&2; exit 2; }
PY=$PY_ABS   # absolute, but not symlink-resolved (a venv's python must stay inside the venv)

if [ -e "$OUT" ] && [ -n "$(ls -A "$OUT" 2>/dev/null)" ]; then
  echo "OUTDIR $OUT exists and is not empty: remove it first (rm -rf $OUT)" >&2; exit 2
fi
mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)

export PYTHONPATH="$CK:$H"          # the checkout's packages win over any installed copy
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMEXPR_NUM_THREADS=1
export PYTHONHASHSEED=0 TZ=UTC MPLBACKEND=Agg
unset CI || true
cd "$CK" || exit 2

LOGS="$OUT/_logs"; mkdir -p "$LOGS"
TIMES="$OUT/_timings.tsv"; : > "$TIMES"
FAILS=0

"$PY" -c 'import sbo,twin,alip,aircraft;print(sbo.__file__);print(twin.__file__);print(alip.__file__);print(aircraft.__file__)' > "$LOGS/imports.txt" 2>&1
case "$(head -1 "$LOGS/imports.txt")" in
  "$CK"/*) ;;
  *) echo "ERROR: sbo not imported from $CK with $PY (set PY to a Python with the project's" \
       "dependencies): $(tail -3 "$LOGS/imports.txt")" >&2; exit 2;;
esac
"$PY" - > "$LOGS/python.txt" 2>&1 <<'EOF'
import importlib.metadata as md
import sys

print(sys.executable)
print(sys.version.replace("\n", " "))
for name in ("numpy", "scipy", "torch", "optuna", "botorch", "jsbsim", "matplotlib", "pyarrow"):
    try:
        print(name, md.version(name))
    except md.PackageNotFoundError:
        print(name, "-")
EOF
echo "$OUT" > "$LOGS/outdir.txt"
git -C "$CK" rev-parse HEAD > "$LOGS/checkout_commit.txt" 2>&1
git -C "$CK" status --porcelain > "$LOGS/checkout_status_before.txt" 2>&1

# The cmd: user problem runs this python on the harness's problem module; the command line holds
# machine paths, so its TOML is written here rather than committed.
mkdir -p "$OUT/_harness"
"$PY" - "$PY" "$H/bitid_userprob.py" > "$OUT/_harness/user_command.toml" <<'EOF' || exit 2
import json
import shlex
import sys

print("[run]")
print("problem = " + json.dumps("cmd:" + shlex.join(sys.argv[1:3])))
print("[problem]")
print("inputs = { a = [-1.0, 1.0], b = [-1.0, 1.0] }")
print('outputs = ["y", "z"]')
print("[objective]")
print("targets = { y = 0.0, z = 0.1 }")
EOF

# run NAME cmd...: stdout -> _logs/NAME.stdout, stderr -> _logs/NAME.stderr, time + rc -> _timings.tsv
run() {
  local name=$1; shift
  if [ "$ONLY" != "  " ] && [[ "$ONLY" != *" $name "* ]]; then return 0; fi
  local t0 t1 rc dt
  t0=$(date +%s.%N)
  "$@" > "$LOGS/$name.stdout" 2> "$LOGS/$name.stderr" < /dev/null
  rc=$?
  t1=$(date +%s.%N)
  dt=$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.1f", b - a}')
  printf '%s\t%s\t%s\n' "$name" "$dt" "$rc" >> "$TIMES"
  printf '%-22s %6s s  rc=%s\n' "$name" "$dt" "$rc"
  echo "$rc" > "$LOGS/$name.rc"
  [ "$rc" -eq 0 ] || FAILS=$((FAILS + 1))
}

# ---- a. twin flights --------------------------------------------------------------------------
mkdir -p "$OUT/twin"
run twin_nominal   "$PY" -m twin --iloads nominal --json --log "$OUT/twin/nominal.csv"
run twin_aero      "$PY" -m twin --iloads nominal --aero drag=1.11,lift=0.99,pitch_moment=1.13 --json --log "$OUT/twin/aero.csv"
run twin_wind_turb "$PY" -m twin --iloads nominal --wind 12 --crosswind 6 --turbulence moderate --seed 3 --json --log "$OUT/twin/wind_turb.csv"
run twin_rigid     "$PY" -m twin --iloads nominal --no-flex --no-slosh --weight 205000 --turbulence light --seed 11 --json --log "$OUT/twin/rigid.csv" --plot "$OUT/twin/rigid_plot.png"
for n in twin_nominal twin_aero twin_wind_turb twin_rigid; do   # the --json line as an artefact
  [ -s "$LOGS/$n.stdout" ] && cp "$LOGS/$n.stdout" "$OUT/twin/$n.json"
done

# ---- b. landing optimisations -----------------------------------------------------------------
OPT=("$PY" -m sbo.optimize --quiet --seed 0)
run opt_surrogate  "${OPT[@]}" --initial 24 --iterations 3 --trials 2 --workers 2 --out "$OUT/opt_surrogate"
run opt_ensemble   "${OPT[@]}" --method ensemble --initial 12 --batch 2 --iterations 3 --workers 2 --out "$OUT/opt_ensemble"
run opt_sobol      "${OPT[@]}" --method sobol --initial 12 --iterations 4 --workers 2 --out "$OUT/opt_sobol"
run opt_botorch    "${OPT[@]}" --method botorch-composite --initial 12 --iterations 2 --workers 2 --out "$OUT/opt_botorch"
run opt_aero_w1    "${OPT[@]}" --initial 16 --iterations 2 --trials 0 --starts 20 --steps 100 --workers 1 --aero drag=1.11,lift=0.99,pitch_moment=1.13 --seed 2 --out "$OUT/opt_aero_w1"
# resume path: 1 iteration, then --resume up to 3 iterations (same store)
run opt_resume_1   "${OPT[@]}" --initial 16 --iterations 1 --trials 2 --starts 30 --steps 200 --workers 2 --out "$OUT/opt_resume"
run opt_resume_2   "${OPT[@]}" --initial 16 --iterations 3 --trials 2 --starts 30 --steps 200 --workers 2 --out "$OUT/opt_resume" --resume

# ---- c. analytic / user problems --------------------------------------------------------------
run opt_branin     "${OPT[@]}" --problem branin --initial 10 --iterations 5 --trials 2 --workers 1 --out "$OUT/opt_branin"
run opt_landinglike "${OPT[@]}" --problem landing-like --method ensemble --batch 2 --initial 28 --iterations 3 --workers 2 --out "$OUT/opt_landinglike"
run opt_callable   "${OPT[@]}" --config "$H/user_callable.toml" --initial 16 --iterations 4 --trials 2 --starts 30 --steps 200 --workers 2 --out "$OUT/opt_callable"
run opt_command    "${OPT[@]}" --config "$OUT/_harness/user_command.toml" --method ensemble --batch 2 --initial 10 --iterations 3 --trials 0 --starts 20 --steps 100 --workers 2 --out "$OUT/opt_command"
run api_driver     "$PY" "$H/api_driver.py" "$OUT/api_driver"

# ---- d. Monte Carlo (its module moved: the first of these that exists) -------------------------
# A plain module, or a package with a __main__ (a package without one cannot be run with -m).
MC=""
for m in twin.montecarlo sbo.montecarlo; do
  if "$PY" -c "import importlib.util,sys; s=importlib.util.find_spec('$m'); sys.exit(0 if s and (s.submodule_search_locations is None or importlib.util.find_spec('$m.__main__')) else 1)" 2>/dev/null; then MC=$m; break; fi
done
echo "${MC:-NONE}" > "$LOGS/montecarlo_module.txt"
if [ -n "$MC" ]; then
  run mc_moderate  "$PY" -m "$MC" --iloads nominal --n 40 --workers 2 --out "$OUT/mc_moderate" --quiet
  run mc_severe_w1 "$PY" -m "$MC" --iloads nominal --aero drag=1.05,lift=1.02 --turbulence severe --n 12 --seed 7 --workers 1 --out "$OUT/mc_severe_w1" --quiet
else
  echo "ERROR: no Monte Carlo module found" >&2; FAILS=$((FAILS + 1))
fi

# ---- e. robust design -------------------------------------------------------------------------
run opt_robust     "${OPT[@]}" --robust 4 --initial 12 --iterations 2 --trials 2 --workers 2 --out "$OUT/opt_robust"

# ---- f. studies smoke (outputs into OUTDIR, no RESULTS.md) ------------------------------------
run studies_smoke  "$PY" scripts/studies.py --smoke --out "$OUT/studies" --store "$OUT/studies/store.sqlite" --no-results --workers 2 --quiet

git -C "$CK" status --porcelain > "$LOGS/checkout_status_after.txt" 2>&1
if ! cmp -s "$LOGS/checkout_status_before.txt" "$LOGS/checkout_status_after.txt"; then
  echo "NOTE: git status of $CK changed during the run (see $LOGS/checkout_status_*.txt)"
fi
awk -F'\t' '{s+=$2} END {printf "total %.1f s\n", s}' "$TIMES"
echo "failed workloads: $FAILS"
[ "$FAILS" -eq 0 ]
