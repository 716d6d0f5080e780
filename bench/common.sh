# Shared helpers of the benchmark scripts (sourced, not run).
# run_timed NAME LOG CMD...: runs CMD under /usr/bin/time -v, records wall seconds and peak RSS
# (MiB) in the variables WALL_<NAME> and RSS_<NAME>.
run_timed() {
  local name=$1 log=$2; shift 2
  local tfile; tfile=$(mktemp)
  local t0 t1 rc=0
  t0=$(date +%s.%N)
  /usr/bin/time -v -o "$tfile" "$@" > "$log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  printf -v "WALL_$name" '%s' "$(python3 -c "print(f'{$t1-$t0:.2f}')")"
  printf -v "RSS_$name" '%s' "$(awk '/Maximum resident set size/ {printf "%.0f", $6/1024}' "$tfile")"
  rm -f "$tfile"
  if [[ $rc -ne 0 ]]; then echo "$name failed (exit $rc), see $log" >&2; tail -5 "$log" >&2; fi
  return $rc
}
ratio() { python3 -c "a=$1; b=$2; print(f'{a/b:.2f}' if b > 0 else 'n/a')"; }
