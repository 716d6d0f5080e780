# Shared helpers of the benchmark scripts (sourced, not run).
# run_timed NAME LOG CMD...: runs CMD under /usr/bin/time -v, records wall seconds, CPU seconds
# (user + system, all threads: less sensitive than wall time to other load on a shared machine)
# and peak RSS (MiB) in the variables WALL_<NAME>, CPU_<NAME> and RSS_<NAME>.
run_timed() {
  local name=$1 log=$2; shift 2
  local tfile; tfile=$(mktemp)
  local t0 t1 rc=0
  t0=$(date +%s.%N)
  /usr/bin/time -v -o "$tfile" "$@" > "$log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  printf -v "WALL_$name" '%s' "$(python3 -c "print(f'{$t1-$t0:.2f}')")"
  printf -v "RSS_$name" '%s' "$(awk '/Maximum resident set size/ {printf "%.0f", $6/1024}' "$tfile")"
  printf -v "CPU_$name" '%s' "$(awk '/User time|System time/ {s += $NF} END {printf "%.2f", s}' "$tfile")"
  rm -f "$tfile"
  if [[ $rc -ne 0 ]]; then echo "$name failed (exit $rc), see $log" >&2; tail -5 "$log" >&2; fi
  return $rc
}
ratio() { python3 -c "a=$1; b=$2; print(f'{a/b:.2f}' if b > 0 else 'n/a')"; }
# psfm_peak_mib REPORT_JSON RSS_MIB: the larger of RSS_MIB and the largest stage peak in a psfm
# report.json. psfm resets the kernel's peak-RSS mark per stage, which lowers what /usr/bin/time
# sees, so the stage peaks (report.json's peak_memory_mb) are the run's true peak.
psfm_peak_mib() {
  python3 - "$1" "$2" <<'PY'
import json, os, sys
path, rss = sys.argv[1], int(float(sys.argv[2] or 0))
stages = json.load(open(path))["stages"] if os.path.exists(path) else []
print(max([rss] + [round(s["peak_memory_mb"]) for s in stages]))
PY
}
