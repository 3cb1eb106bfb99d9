#!/bin/sh
# The Python env beside Gymnasium-Robotics' FetchPush-v4, trainings paused.
cd "$(dirname "$0")/../../.."
# (trainings were paused with SIGSTOP here)
echo "load $(cat /proc/loadavg)"; lscpu | grep "Model name"; grep -o -m1 "avx512f" /proc/cpuinfo || echo "no avx512"
${PYTHON:-python3} bench/python_env_speed.py --task FetchPush-v4 --steps 20000 --repeats 5 2>&1 | grep -v -i "warn\|adroit" | tail -7
echo "load $(cat /proc/loadavg)"
# (and resumed with SIGCONT)
