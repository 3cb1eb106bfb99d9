#!/usr/bin/env bash
# `piper view` in a real browser (headless Chromium): a tiny in-process run
# (FetchPush, so the object is drawn too),
# `piper eval --record`, `piper view`, then the page loaded at two steps
# (`?episode=0&step=K`): it must report "ready" with no console error, and
# its scene state (the #state element: gripper, object, goal of the shown
# step) must differ between the steps; finally a screenshot.
#
# Usage: deploy/tests/view_in_chromium.sh [SCREENSHOT.png]
#   PIPER      the piper binary (default target/release/piper)
#   CHROMIUM   the browser (default: chromium, else chromium-browser)
#   RUN        evaluate this run directory instead of training a tiny one
# Needs Chromium (Debian: apt-get install -y chromium).
set -euo pipefail
cd "$(dirname "$0")/../.."
piper=${PIPER:-target/release/piper}
browser=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
if [[ -z "$browser" ]]; then
    echo "view_in_chromium: no chromium found (apt-get install -y chromium)" >&2
    exit 1
fi
shot=${1:-}
work=$(mktemp -d "${TMPDIR:-/tmp}/piper-view-chromium.XXXXXX")
trap 'rm -rf "$work"' EXIT

run=${RUN:-}
if [[ -z "$run" ]]; then
    run="$work/run"
    "$piper" train --inproc --task FetchPush-v4 --algo sac --seed 1 --steps 600 \
        --eval-episodes 2 --eval-every 600 --out "$run" >/dev/null 2>"$work/train.log" \
        || { cat "$work/train.log" >&2; exit 1; }
fi
"$piper" eval --run "$run" --episodes 3 --record "$work/episodes.json" >/dev/null 2>"$work/eval.log" \
    || { cat "$work/eval.log" >&2; exit 1; }
"$piper" view "$work/episodes.json" --out "$work/page.html" 2>"$work/view.log" \
    || { cat "$work/view.log" >&2; exit 1; }

# Chromium's own profile and crash dirs stay in $work.
flags=(--headless --no-sandbox --disable-gpu --no-first-run --user-data-dir="$work/profile"
       --enable-logging=stderr --v=0 --virtual-time-budget=2000)
url="file://$work/page.html"

# The page at step K: its DOM in $work/dom-K.html, the browser's log in $work/log-K.txt.
load() {
    "$browser" "${flags[@]}" --dump-dom "$url?episode=0&step=$1" \
        >"$work/dom-$1.html" 2>"$work/log-$1.txt" || true
}
# The text of the element with id $2 in DOM file $1.
element() {
    sed -n "s:.*<[a-z]* id=\"$2\"[^>]*>\([^<]*\)<.*:\1:p" "$1" | head -n 1
}

fail=0
for k in 0 40; do
    load "$k"
    status=$(element "$work/dom-$k.html" status)
    if [[ "$status" != "ready" ]]; then
        echo "view_in_chromium: step $k: page status '$status' (expected 'ready')" >&2
        fail=1
    fi
    if grep -E 'CONSOLE|Uncaught|piper view:' "$work/log-$k.txt" | grep -viE 'source: (chrome|devtools)' >&2; then
        echo "view_in_chromium: step $k: console messages (above)" >&2
        fail=1
    fi
done
s0=$(element "$work/dom-0.html" state)
s40=$(element "$work/dom-40.html" state)
echo "step 0:  $s0"
echo "step 40: $s40"
if [[ -z "$s0" || "$s0" == "$s40" ]]; then
    echo "view_in_chromium: the scene did not change between step 0 and step 40" >&2
    fail=1
fi
if [[ -n "$shot" ]]; then
    "$browser" "${flags[@]}" --hide-scrollbars --window-size=1000,720 \
        --screenshot="$work/shot.png" "$url?episode=0&step=30" 2>"$work/log-shot.txt" >/dev/null || true
    if [[ ! -s "$work/shot.png" ]]; then
        echo "view_in_chromium: no screenshot" >&2
        cat "$work/log-shot.txt" >&2
        fail=1
    else
        mkdir -p "$(dirname "$shot")"
        cp "$work/shot.png" "$shot"
        echo "screenshot: $shot"
    fi
fi
if [[ $fail -ne 0 ]]; then
    echo "view_in_chromium: FAILED (browser logs in the messages above)" >&2
    exit 1
fi
echo "view_in_chromium: ok"
