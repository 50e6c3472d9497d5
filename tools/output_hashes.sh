#!/usr/bin/env bash
# Hash what the command lines write, for refactors that must not change behaviour.
#
#   tools/output_hashes.sh OUTDIR        (run from the repository root)
#
# Runs every shipped scenario's `simcrowd run` (full duration) and a small `simcrowd generate`
# (seeds 0-1, 12 s, jrdb-like noise), one 2-worker generate, `simcrowd demo`, a top-down and a
# camera render, and writes OUTDIR/hashes.txt (sha256 of every file written) and OUTDIR/rc.txt
# (exit codes). Compare two runs with `diff A/hashes.txt B/hashes.txt`; demo.txt holds a timing
# line and manifest.json files hold the scenario file's absolute path, so compare runs made from
# the same checkout folder. About one minute on two cores.
set -u
OUT=$(realpath -m "$1"); rm -rf "$OUT"; mkdir -p "$OUT"
for s in simcrowd/scenarios/*.yaml; do
  n=$(basename "$s" .yaml)
  simcrowd run "$n" --out "$OUT/run_$n" --no-progress > "$OUT/run_$n.log" 2>&1; echo "run $n rc=$?" >> "$OUT/rc.txt"
  simcrowd generate "$n" --seeds 0-1 --duration 12 --noise jrdb-like --out "$OUT/gen_$n" --no-progress > "$OUT/gen_$n.log" 2>&1
  echo "gen $n rc=$?" >> "$OUT/rc.txt"
done
simcrowd generate campus plaza --seeds 3,5 --duration 8 --workers 2 --out "$OUT/gen_multi" --no-progress > "$OUT/gen_multi.log" 2>&1
echo "gen multi rc=$?" >> "$OUT/rc.txt"
simcrowd demo --out "$OUT/demo.gif" --no-progress > "$OUT/demo.txt" 2>&1; echo "demo rc=$?" >> "$OUT/rc.txt"
simcrowd render plaza --out "$OUT/render_plaza.png" > /dev/null 2>&1; echo "render rc=$?" >> "$OUT/rc.txt"
simcrowd render campus --camera --duration 5 --out "$OUT/render_cam.gif" > /dev/null 2>&1; echo "render cam rc=$?" >> "$OUT/rc.txt"
(cd "$OUT" && find . -type f ! -name "*.log" ! -name hashes.txt | sort | xargs sha256sum > hashes.txt)
echo "wrote $OUT/hashes.txt ($(wc -l < "$OUT/hashes.txt") files)"
