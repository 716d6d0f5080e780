#!/usr/bin/env bash
# Renders DIR/report.html in headless Chromium, saves DIR/report.png, and checks that every
# section rendered: each section title present, no section marked "Not available", and
# every section that should hold a figure has an <svg>. Exit 1 on a missing section.
#   tools/screenshot-report.sh DIR
set -euo pipefail
DIR=${1:?usage: tools/screenshot-report.sh OUTPUT_DIR}
HTML=$(cd "$DIR" && pwd)/report.html
[[ -f $HTML ]] || { echo "no $HTML" >&2; exit 1; }
command -v chromium >/dev/null || { echo "chromium missing: tools/install-deps.sh --bench" >&2; exit 1; }
PROFILE=$(mktemp -d)
FLAGS=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$PROFILE")
chromium "${FLAGS[@]}" --window-size=1600,5200 --screenshot="$DIR/report.png" "file://$HTML" >/dev/null 2>&1
chromium "${FLAGS[@]}" --dump-dom "file://$HTML" > "$PROFILE/dom.html" 2>/dev/null
rm -rf "$PROFILE/Default"
python3 - "$PROFILE/dom.html" <<'PY'
import re, sys
dom = open(sys.argv[1]).read()
sections = re.findall(r"<section><h2>(.*?)</h2>(.*?)</section>", dom, re.S)
bad = 0
for title, body in sections:
    figure_expected = not title.startswith(("Summary", "Images that failed", "Check-point"))
    missing = "Not available" in body or (figure_expected and "<svg" not in body)
    print(f"{'MISSING' if missing else 'ok':8s} {title}")
    bad += missing
if len(sections) < 8:
    print(f"only {len(sections)} sections rendered"); bad += 1
sys.exit(1 if bad else 0)
PY
echo "screenshot: $DIR/report.png"
