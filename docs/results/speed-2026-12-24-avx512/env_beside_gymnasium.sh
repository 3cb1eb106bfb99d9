#!/bin/sh
cd "$(dirname "$0")/../../.."
# (trainings were paused with SIGSTOP here)
echo "load $(cat /proc/loadavg)"
target/release/piper bench env --steps 3000 --repeats 3 2>/dev/null
target/release/piper bench env --steps 3000 --repeats 3 --no-annotation 2>/dev/null
${PYTHON:-python3} bench/gym_env_steps.py --steps 3000 --repeats 3 2>&1 | grep -v -i "warn\|adroit" | tail -6
target/release/piper bench env --steps 3000 --repeats 3 --no-annotation 2>/dev/null
target/release/piper bench env --steps 3000 --repeats 3 2>/dev/null
echo "load $(cat /proc/loadavg)"
# (and resumed with SIGCONT)
